// core/kernel/next_decision.hpp — a run driven from outside, decision by decision.
//
// The kernel normally asks a policy at every decision. A driver that decides itself (the
// Python environment's Stepper, the exact optimum's search, a lookahead host ranking many
// sandboxes' decisions in one call) turns stepping on: the run's DecisionRounds then pause
// the run before each decision, with the decider's Observation ready, and go on when the
// driver decides. NextDecision is that protocol (DecisionRounds::set_stepping, find_pending,
// decide_pending) in one place, whatever the rounds (ideal or a protocol):
//
//   NextDecision next(sim);          // sim started (run_setup) or restored; a view: one per use
//   next.begin();                    // the rounds pause before each decision from now on
//   while (next.reach(until)) {      // false: the run ended, or its next event lies after until
//       const Observation& obs = next.observation();   // robot next.robot() decides
//       next.decide(policy);         // the first action valid against the true state
//   }
//   next.end();                      // the rounds decide by themselves again (optional)
//
// Under a protocol without an estimator (RunSetup::estimator), an earlier robot's action that did
// not arrive is estimated as a hold in place (the live decisions come only from decide()).
#pragma once
#include <limits>

#include "core/kernel/simulation.hpp"

namespace seqalloc {

class NextDecision {
public:
    static constexpr Tick kForever = std::numeric_limits<Tick>::max();

    explicit NextDecision(Simulation& sim) noexcept : sim_(sim) {}

    // Stepping on: the rounds pause before each decision (until end()).
    void begin() noexcept;
    void end() noexcept;

    // Runs the events up to the next decision, the run's end, or `until` (time then stands at
    // `until` when nothing happens up to it); `observer` sees every event. Returns pending().
    bool reach(Tick until = kForever, EventObserver* observer = nullptr);
    // A decision waits (the run has not ended).
    bool pending() const noexcept;
    int robot() const noexcept;  // the robot deciding now, -1 when none
    // The decider's Observation (what a policy would be given); valid while pending().
    const Observation& observation() const noexcept;
    // The pending robot decides by `policy` (the first action valid against the true state, a
    // hold when none is; `observer` sees it); then the next robot of the same round, if any, is
    // pending, at the same time. Call it only while pending().
    void decide(Policy& policy, EventObserver* observer = nullptr);

private:
    Simulation& sim_;
};

}  // namespace seqalloc
