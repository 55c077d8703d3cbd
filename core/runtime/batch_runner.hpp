// core/runtime/batch_runner.hpp — many numbered runs on worker threads, delivered in order.
//
// Run r of a job list is simulated with the streams of (scenario seed, r) by whichever
// worker takes it; results reach the sink on the calling thread in job order, so the
// sink (the one database writer) never races and output is independent of the thread
// count. Workers never touch SQLite.
//
//   BatchRunner runner(scenarios, policies, threads);
//   runner.run(jobs, [&](const JobResult& r) { store.add_run(...); });
//   runner.run(n, [&](std::size_t i) { return Job{0, 0, first + i}; }, sink);  // streamed
#pragma once
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/simulation.hpp"
#include "core/runtime/plugin_loader.hpp"

namespace seqalloc {

struct PolicySpec {
    const PolicyLibrary* library = nullptr;
    PolicyConfig config;
    std::string config_text;  // canonical "k=v;k=v", stored with each run
};

struct Job {
    int scenario = 0;  // index into the runner's scenarios
    int policy = 0;    // index into the runner's policies
    std::uint64_t run_number = 0;
};

struct JobResult {
    Job job;
    RunResult result;
    // The run's proven bound (instance_bound() of its loads); NaN with robot failures.
    double instance_bound = std::numeric_limits<double>::quiet_NaN();
    double wall_time_s = 0;
};

class BatchRunner {
public:
    // `threads` worker threads simulate while the calling thread consumes results, so
    // with one worker the sink (SQLite) and the simulation overlap; 0 simulates on the
    // calling thread itself. Results are identical for every value.
    BatchRunner(std::vector<ScenarioDef> scenarios, std::vector<PolicySpec> policies, int threads);

    // Simulates every job; calls `sink` in job order on this thread. A policy exception
    // stops the batch and is rethrown here (after the workers have stopped).
    void run(const std::vector<Job>& jobs, const std::function<void(const JobResult&)>& sink,
             const std::function<void(std::size_t done, std::size_t total)>& progress = {});
    // Same for the jobs job(0) .. job(n - 1), made when a worker takes them: called in order,
    // one call at a time (under the runner's lock, so it may keep a cursor). Nothing is held
    // per job but the bounded window of finished results waiting their turn, however large n is.
    void run(std::size_t n, const std::function<Job(std::size_t)>& job,
             const std::function<void(const JobResult&)>& sink,
             const std::function<void(std::size_t done, std::size_t total)>& progress = {});

    const std::vector<ScenarioDef>& scenarios() const noexcept { return scenarios_; }
    int threads() const noexcept { return threads_; }

private:
    std::vector<ScenarioDef> scenarios_;
    std::vector<PolicySpec> policies_;
    int threads_;
};

// Creates `spec`'s policy and starts it (begin_run) on run 0 of `def` without simulating, so a
// policy that builds what it needs when a run starts (the rollout's base policy and its model)
// fails here, before anything is written, not in a worker thread. Throws what the plugin throws.
void probe_policy(const PolicySpec& spec, const ScenarioDef& def);

// One run outside any batch: the building block of the runner, tests and benchmarks.
RunResult simulate_one(const ScenarioDef& def, Policy& policy, std::uint64_t run_number,
                       EventObserver* observer = nullptr);

}  // namespace seqalloc
