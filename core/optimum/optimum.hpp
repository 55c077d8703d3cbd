// core/optimum/optimum.hpp — the exact clairvoyant optimum of one small pipeline (docs/optimum.md).
//
// A depth-first branch and bound over copies of the kernel's own Simulation: at every decision
// it branches over the actions the kernel accepts (hold included), so it searches exactly the
// schedules a policy could produce. It knows the realised loads (clairvoyant by design; no
// policy ever sees them) and proves the best completion time, or, when the time limit stops it,
// reports the best schedule found and a proven lower bound.
//
//   OptimumOptions opt;  opt.time_limit_s = 60;
//   OptimumResult r = solve_optimum(def, seed, run, opt);   // throws InputError: comm, failures
//   ScriptedPolicy replay(r.schedule);                       // core/optimum/scripted_policy.hpp
//
// Exponential in the worst case: meant for n_s of a few dozen segments and 2-4 robots.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/simulation.hpp"
#include "core/kernel/task_field.hpp"
#include "seqalloc/action.hpp"

namespace seqalloc {

// One decision of a schedule: robot `robot` takes `action` (in the kernel's decision order).
struct Decision {
    int robot = 0;
    Action action;
    bool operator==(const Decision&) const = default;
};
using Schedule = std::vector<Decision>;

struct OptimumProgress {
    std::uint64_t nodes = 0;
    double seconds = 0;
    double best = 0;        // completion of the best schedule so far (steps; inf: none)
    double root_bound = 0;  // the root's estimate (steps)
};

struct OptimumOptions {
    double time_limit_s = 60;  // the search stops here (proven = false)
    // A schedule known to be valid (e.g. greedy's run) and its completion time in steps: the
    // first incumbent. Empty: none (the first dive finds one).
    Schedule initial_schedule;
    double initial_completion = 0;
    bool use_table = true;  // the transposition table (tests switch it off)
    // The instance bound in the estimate (tests switch it off to check the bound against an
    // optimum found without it).
    bool use_instance_bound = true;
    std::size_t table_slots = std::size_t{1} << 23;  // at most (grows); 24 bytes each
    // The search stops (proven = false, memory_stop) when the simulations its DFS levels hold
    // would pass this (a path has one level per decision, each up to 2(k+1) copies).
    std::size_t memory_bytes = std::size_t{2} << 30;
    // Called about every `progress_every_s` seconds during long searches (may be empty).
    std::function<void(const OptimumProgress&)> progress;
    double progress_every_s = 10;
};

struct OptimumResult {
    double completion = 0;     // of `schedule`, in steps
    Schedule schedule;         // the best schedule found
    double lower_bound = 0;    // proven: no schedule completes before it (= completion if proven)
    bool proven = false;       // the search completed: completion is the optimum
    std::uint64_t nodes = 0;   // decisions expanded
    bool memory_stop = false;  // stopped by OptimumOptions::memory_bytes, not the time limit
    std::uint64_t table_hits = 0;
    double seconds = 0;
    double root_bound = 0;      // the estimate at the first decision (with instance_bound)
    double instance_bound = 0;  // instance_bound(info, loads).value
};

// The optimum of run `run` of `seed` on `def` (its loads from the run's streams). Throws
// InputError when def has comm != ideal or robot failures on.
OptimumResult solve_optimum(const ScenarioDef& def, std::uint64_t seed, std::uint64_t run,
                            const OptimumOptions& opt = {});
// The same on a given task field (tests).
OptimumResult solve_optimum(const ScenarioDef& def, const TaskField& field, std::uint64_t seed,
                            std::uint64_t run, const OptimumOptions& opt = {});

// One run of `policy` on `field` (the streams of (seed, run)); `result` (may be null) gets its
// figures. Returns the decisions the kernel applied, in order (a refused proposal as the hold
// the kernel applied instead).
Schedule record_schedule(const ScenarioDef& def, const TaskField& field, std::uint64_t seed,
                         std::uint64_t run, Policy& policy, RunResult* result = nullptr);
// `schedule` through Simulation::run with a ScriptedPolicy (not stepping). Throws
// std::runtime_error when the run asks another robot than recorded or leaves decisions unused.
RunResult replay_schedule(const ScenarioDef& def, const TaskField& field, std::uint64_t seed,
                          std::uint64_t run, const Schedule& schedule);

// Throws InputError unless the search can run `def` (ideal decisions, no failures).
void check_optimum_scenario(const ScenarioDef& def);

}  // namespace seqalloc
