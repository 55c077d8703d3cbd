// seqalloc/host.hpp — services the kernel offers to policies through RunContext::host.
//
// A policy never reaches into the world; when it needs more than its Observation (a
// lookahead model, another policy to use as a base) it asks the host. The host is
// versioned with the plugin API: new services are appended as new virtual functions.
#pragma once
#include <memory>
#include <string>

#include "seqalloc/policy.hpp"

namespace seqalloc {

class Host {
public:
    virtual ~Host() = default;
};

}  // namespace seqalloc
