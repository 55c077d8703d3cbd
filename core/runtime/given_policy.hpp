// core/runtime/given_policy.hpp — a policy that proposes one given action, for callers that
// choose the actions themselves and hand each to the kernel as a decision round would: the
// Stepper (Python environment), the exact optimum's search, tests. The kernel applies it when
// valid, else the robot holds (a refused proposal, counted).
#pragma once
#include <seqalloc/policy.hpp>

namespace seqalloc {

class GivenPolicy final : public Policy {
public:
    explicit GivenPolicy(const Action& a) : a_(a) {}
    void rank(const Observation&, ActionList& out) override { out.push_back(a_); }

private:
    Action a_;
};

}  // namespace seqalloc
