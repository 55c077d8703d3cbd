// seqalloc/host.hpp — services the kernel offers to policies through RunContext::host.
//
// A policy never reaches into the world; when it needs more than its Observation (a
// lookahead model, another policy to use as a base) it asks the host:
//
//   const seqalloc::Host& host = *ctx.host;
//   auto base = host.create_policy("greedy", {});          // any plugin, by name or path
//   auto model = host.make_sandbox(obs, rng);              // the world as obs knows it
//   auto trial = model->clone();                           // cheap copy: same sampled loads
//   trial->assign(*model);                                 // the same into a used sandbox
//   trial->force(obs.self, candidate);                     // my candidate action
//   double reward = trial->advance(*base, 4.0);            // 4 steps, everyone on `base`
//   double v; trial->value(*base, obs.self, v);            // V(s^{t+4}), if base has one
//   host.advance_all(trials, *base, 4.0, rewards);         // many trials, decisions batched
//
// A sandbox runs the same kernel as real runs. It is built from the Observation only:
// loads of unfinished tasks and leaks are drawn from the priors, never read from the
// real run; a task under way lasts at least past the time already spent on it.
#pragma once
#include <memory>
#include <span>
#include <string>

#include "seqalloc/policy.hpp"

namespace seqalloc {

class Sandbox {
public:
    virtual ~Sandbox() = default;
    virtual std::unique_ptr<Sandbox> clone() const = 0;
    // Apply `a` now for `robot`, which must be deciding; returns why it was refused.
    virtual Rejection force(int robot, const Action& a) = 0;
    // Advance `steps` time steps (or to the end of the run) with every robot that
    // decides following `base`. Returns the reward gathered meanwhile by all robots,
    // §IV-C: task units completed plus segments moved (partial work counts).
    virtual double advance(Policy& base, double steps) = 0;
    virtual bool ended() const = 0;
    virtual double now_steps() const = 0;  // the completion time once ended()
    // Becomes what other.clone() would be (`other` from the same host), reusing this
    // sandbox's storage: no allocation once it has held a world of that size.
    virtual void assign(const Sandbox& other) = 0;
    // Appended: a terminal value of the sandbox's state (the rollout's V(s^{t+m})): robot
    // `robot`'s value at its next decision (-1: the sum over the robots that have not
    // finished), that is the reward left in its current action (segments still to move, the
    // sampled work still to do) plus valuer.value() of the Observation in which it decides next
    // (at its action's end, its task done, the others as they are, no earlier actions).
    // Returns false when `valuer` has no value().
    virtual bool value(Policy& valuer, int robot, double& v) = 0;
    // Appended: a lookahead that expects robot failures. From now on every robot of the
    // sandbox that has not failed fails after an exponential lifetime of mean `mtbf_steps`
    // drawn from `rng`, for good (the rollout's option failure_mtbf). Call it before cloning:
    // the clones share the lifetimes. Returns false when the host does not model failures.
    virtual bool assume_failures(double mtbf_steps, Rng& rng) {
        (void)mtbf_steps, (void)rng;
        return false;
    }
};

class Host {
public:
    virtual ~Host() = default;
    virtual std::unique_ptr<Sandbox> make_sandbox(const Observation& obs, Rng& rng) const = 0;
    // Creates another policy (a name from `seqalloc policies`, or a path to a .so), its
    // options checked against its declaration as for --policy-opt. Throws std::runtime_error
    // with a one-line reason when it cannot.
    virtual PolicyPtr create_policy(const std::string& spec, const PolicyConfig& config) const = 0;
    // rewards[i] = boxes[i]->advance(base, steps) for every i (sandboxes of this host), with
    // the same results; when `base` offers Policy::rank_batch the boxes advance side by side
    // and the robots that decide at the same point in several boxes are ranked in one call.
    virtual void advance_all(std::span<Sandbox* const> boxes, Policy& base, double steps,
                             std::span<double> rewards) const = 0;
    // Threads a policy may use within one decision (those of --threads that no other run
    // occupies: one run with --threads 2 gets 2). advance_all may be called from several
    // threads at once on different sandboxes, each with its own base policy instance.
    virtual int threads() const { return 1; }
};

}  // namespace seqalloc
