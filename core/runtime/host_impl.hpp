// core/runtime/host_impl.hpp — the kernel's implementation of seqalloc::Host (seqalloc/host.hpp).
//
// One KernelHost per worker thread: sandboxes are Simulation copies, and policies a
// plugin asks for come from a process-wide cache of loaded libraries.
#pragma once
#include <seqalloc/host.hpp>

#include "core/kernel/simulation.hpp"

namespace seqalloc {

class KernelHost final : public Host {
public:
    std::unique_ptr<Sandbox> make_sandbox(const Observation& obs, Rng& rng) const override;
    PolicyPtr create_policy(const std::string& spec, const PolicyConfig& config) const override;
};

// Draws the loads a robot that knows `obs` would expect: done tasks keep their known
// load; the others are drawn from the priors (leak with p_lek); a task under way lasts
// longer than the time already spent on it (rejection from the same prior).
void sample_field(const Observation& obs, Rng& rng, TaskField& out);

}  // namespace seqalloc
