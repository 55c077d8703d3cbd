// core/runtime/stepper.hpp — one run, decision by decision, driven from outside the kernel.
//
// The kernel normally asks a policy at every decision. A Stepper turns that around for a caller
// that chooses the actions itself (the Python environment, seqalloc.env.PipelineEnv): it runs
// the events up to the next decision and stops there with the decider's Observation, the mask of
// the actions the engine accepts now, and the rewards credited since the last decision.
//
//   Stepper s(def);                     // scenario (its communication included)
//   s.reset(def.seed, run);             // at the first decision
//   while (!s.ended()) {
//       const Observation& obs = s.observation();       // robot s.agent() decides
//       s.step(Action{...});            // applied as a decision round would (a hold when refused)
//   }
//   s.result();                         // the RunResult of Simulation::run, trace hash included
//
// Decisions come in the kernel's order (rear first within a round); the simulated time between
// them passes inside step(). The same actions give the same run, event for event, as a policy
// plugin that ranks them first (the trace hash is the same). Rewards follow the training
// tuples of core/runtime/experience.hpp: 1 per segment moved (at the end of the hop) and 1 per
// task unit worked (when the task completes); waiting, paused and holding steps earn 0.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/next_decision.hpp"
#include "core/kernel/simulation.hpp"
#include "core/runtime/host_impl.hpp"

namespace seqalloc {

class Stepper final : private EventObserver {
public:
    // `estimator` (may be null; kept by the caller) estimates an earlier robot's action that did
    // not arrive under a protocol (RunSetup::estimator); null with comm = chain|aloha: actions
    // that did not arrive are estimated as holds in place.
    explicit Stepper(const ScenarioDef& def, Policy* estimator = nullptr);
    Stepper(const Stepper&) = delete;
    Stepper& operator=(const Stepper&) = delete;

    // Starts run `run` of seed `seed` (the streams of `seqalloc run --seed S --first-run R`)
    // and goes to its first decision.
    void reset(std::uint64_t seed, std::uint64_t run);

    bool started() const noexcept { return started_; }
    bool ended() const noexcept { return sim_.ended(); }
    int agent() const noexcept;  // the robot deciding now, -1 when the run ended
    // The decider's Observation (what a policy would be given); valid until the next step().
    const Observation& observation() const;
    // Why the engine would refuse `a` for the decider now (Rejection::none: it accepts it).
    Rejection check(const Action& a) const;
    // out[i] = 1 when action index i (Action::from_index) is accepted now, for i < actions().
    void mask(std::span<std::int8_t> out) const;
    int actions() const noexcept { return 2 * (def_.reach() + 1); }
    // The decider takes `a` (a hold when the engine refuses it: counted as a refusal, as for a
    // policy's proposal); then the run goes on to the next decision or its end. Returns why `a`
    // was refused (Rejection::none when applied).
    Rejection step(const Action& a);
    // Reward credited to each robot since the previous decision (or the start).
    std::span<const double> rewards() const noexcept { return rewards_; }
    // The run's figures so far (final once ended()): completion time, trace hash, counters.
    const RunResult& result() const noexcept;
    const Simulation& simulation() const noexcept { return sim_; }
    const ScenarioDef& scenario() const noexcept { return def_; }

private:
    void on_event(const Simulation& sim, const Event& e) override;

    ScenarioDef def_;
    Policy* estimator_;
    KernelHost host_;
    Simulation sim_;
    NextDecision next_{sim_};  // sim_ decision by decision (core/kernel/next_decision.hpp)
    std::vector<double> rewards_;
    bool started_ = false;
};

}  // namespace seqalloc
