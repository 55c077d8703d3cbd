// core/kernel/lower_bounds.hpp — the paper's lower bounds on the completion time (§III, §IV-A).
//
//   LowerBounds b = lower_bounds(def.info());
//   b.ideal   // eq. (2): loads shared equally, connectivity relaxed
//   b.greedy  // eq. (3) with ξ from eq. (4)
//   b.dqn     // eq. (13) with ξ from eq. (14)
#pragma once
#include <cstdint>
#include <limits>
#include <span>

#include "core/world/failure_config.hpp"
#include "seqalloc/types.hpp"

namespace seqalloc {

struct LowerBounds {
    double expected_load = 0;  // E(Σ m_i), eq. (2) numerator
    double xi_greedy = 0;      // ξ^greedy of eq. (4), clipped at 0
    double xi_dqn = 0;         // ξ^dqn of eq. (14), clipped at 0
    double ideal = 0;
    double greedy = 0;
    double dqn = 0;
    int high_tasks = 0;  // n_sh
    int low_tasks = 0;   // n_sl
    // The expected-value bound with robot failures (docs/model.md, "A bound with failures"):
    // eq. (2) with the expected robot-time available; NaN when the scenario has no failures,
    // +inf when the expected robot-time never covers the work.
    double failure = std::numeric_limits<double>::quiet_NaN();
};

// Every number of `b` but `failure`, as f(name, value) with the names of `seqalloc bounds
// --json` and seqalloc.bounds() (ideal, greedy, dqn, expected_load, xi_greedy, xi_dqn,
// high_tasks, low_tasks), each of its own type.
template <class F>
void for_each_bound(const LowerBounds& b, F&& f) {
    f("ideal", b.ideal);
    f("greedy", b.greedy);
    f("dqn", b.dqn);
    f("expected_load", b.expected_load);
    f("xi_greedy", b.xi_greedy);
    f("xi_dqn", b.xi_dqn);
    f("high_tasks", b.high_tasks);
    f("low_tasks", b.low_tasks);
}

LowerBounds lower_bounds(const ScenarioInfo& info);
// The same with the failure bound of `plan` (off: exactly as above). The cases (docs/model.md,
// "A bound with failures"): mtbf alone, with or without repair; scripted failures alone, with
// or without repair; mtbf and scripted failures without repair. mtbf, scripted failures and
// repair together are not derived: NaN. NaN too when the repair case would have to follow more
// than 2000 expected failures per robot (mtbf below about (E(Σ m_i)/n_r + n_s n_l) / 2000).
LowerBounds lower_bounds(const ScenarioInfo& info, const FailurePlan& plan);

// The proven bound of one pipeline (docs/model.md, "A bound for every run"): from its realised
// loads (`load[i]` = m_i, index 0 unused), no schedule of any policy under the model's rules
// (ideal or protocol decisions, no robot failures) completes before `value`. Each part is a
// bound of its own; value is the largest. Known only once a run has ended, never to a policy.
struct InstanceBound {
    double work = 0;   // n_s n_l + a lower bound on the makespan of the loads on n_r robots
    double chain = 0;  // the connectivity chain: tasks more than (n_r-1)k apart are sequential
    double split = 0;  // a chain task, then the robots behind it and the work past its reach
    double value = 0;  // max of the above
};
InstanceBound instance_bound(const ScenarioInfo& info, std::span<const std::int32_t> load);

// One robot with exponential lifetimes of mean `mtbf` and a deterministic repair time `repair`
// (0 = never), times in time steps: the probability that it is up at t, and its expected
// up-time in [0, t] (the alternating renewal process of the failure bound).
struct Availability {
    double up = 1;
    double uptime = 0;
};
Availability robot_availability(double t, double mtbf, double repair);

}  // namespace seqalloc
