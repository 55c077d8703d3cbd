// results/run_batch.hpp — a batch of Monte Carlo runs of one policy on one scenario, every run
// stored: what `seqalloc run` does and seqalloc.run (python/) calls, between their own
// argument handling and their own printing. The batch runner (core/runtime/batch_runner.hpp)
// runs the jobs; this adds the checks before anything is written, the runs the database holds
// already (skipped), the writer and the figures of the summary.
//
//   LoadedPolicy policy = load_policy(std::make_unique<PolicyLibrary>(PolicyLibrary::open("greedy")),
//                                     config, def);                 // checked on def now
//   RunBatch batch(def, policy.spec, parse_batch_range("20", "0", "2"), store);  // writes nothing
//   if (batch.todo() > 0) batch.run();
//   batch.tally().completion.mean(), batch.writer()->campaign_id()
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/runtime/batch_runner.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "results/result_store.hpp"
#include "results/run_writer.hpp"

namespace seqalloc {

struct LoadedPolicy {
    std::unique_ptr<PolicyLibrary> library;
    PolicySpec spec;
};

// The opened plugin `library` with `config`: creates one instance, started on `def`
// (probe_policy), to check the options and models now, before any database is touched.
// Throws PluginError / InputError.
LoadedPolicy load_policy(std::unique_ptr<PolicyLibrary> library, PolicyConfig config,
                         const ScenarioDef& def);

// n, mean, sd, min and max of a figure over runs.
struct BatchStats {
    std::size_t n = 0;
    double sum = 0, sum2 = 0, min = INFINITY, max = -INFINITY;
    void add(double x) {
        ++n;
        sum += x;
        sum2 += x * x;
        min = std::min(min, x);
        max = std::max(max, x);
    }
    double mean() const { return n ? sum / n : NAN; }
    double sd() const {
        return n > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1))) : 0.0;
    }
};

// The robot-failure figures of every run (ok or not), when the scenario has failures on.
struct FailureTally {
    BatchStats failures, repairs, tasks_lost, tasks_released, work_lost, splits, split_steps;
    double split_max = 0;  // the longest split of any run
    void add(const FailureStats& f);
    // The mean duration of a split (NaN without one).
    double split_mean() const { return splits.sum > 0 ? split_steps.sum / splits.sum : NAN; }
};

// Runs by how they ended (RunStatus order: ok, timeout, stalled, failed). The completion time
// and the wait are over the ok runs only: a run that timed out, stalled or failed (a task
// lost) did not finish the pipeline, so its end time is no completion time.
struct BatchTally {
    explicit BatchTally(bool on) : failures_on(on) {}
    bool failures_on;  // the scenario has failures on: `failed` is counted and printed
    BatchStats completion, wait;
    // Over the ok runs that have an instance bound (none with failures): the bound, the
    // completion / bound ratio, and how many runs met it (they are optimal).
    BatchStats instance, ratio;
    std::size_t at_instance = 0;
    std::array<std::size_t, 4> by_status{};
    FailureTally failure;
    void add(const JobResult& r);
    std::size_t not_ok() const { return by_status[1] + by_status[2] + by_status[3]; }
    std::string not_ok_text() const;
};

// Run numbers first .. first + runs - 1 on `threads` worker threads.
struct BatchRange {
    std::uint64_t first = 0;
    std::size_t runs = 1;
    int threads = 1;
};
// Parses the text of --runs (1..max_runs), --first-run (0..2^62, and the last run at most
// 2^62) and --threads (1..256); InputError naming the field.
BatchRange parse_batch_range(const std::string& runs, const std::string& first_run,
                             const std::string& threads, long long max_runs = 100'000'000);

// Where the runs are stored, and the campaign row that names them.
struct BatchStore {
    std::string db;
    bool again = false;                        // store runs `db` holds already again
    std::optional<std::string> campaign_name;  // default "run SCENARIO POLICY xRUNS"
    std::string command_line;                  // provenance
    std::string scenario_file;                 // "" or the file whose text the campaign keeps
};

// The batch: the constructor checks everything and reads which runs `store` holds already
// (nothing is written; InputError naming the field); run() simulates the others, storing each.
class RunBatch {
public:
    RunBatch(const ScenarioDef& def, const PolicySpec& policy, BatchRange range,
             std::optional<BatchStore> store);
    RunBatch(const RunBatch&) = delete;
    RunBatch& operator=(const RunBatch&) = delete;

    const BatchRange& range() const noexcept { return range_; }
    std::size_t skipped() const noexcept { return stored_.size(); }  // stored already
    std::size_t todo() const noexcept { return range_.runs - stored_.size(); }
    // Runs the todo() runs, in whatever order the workers finish them; progress(done) after
    // each. Returns the runs per second.
    double run(const std::function<void(std::size_t)>& progress = {});

    const RunRecord& record() const noexcept { return rec_; }
    const BatchTally& tally() const noexcept { return tally_; }
    const RunWriter* writer() const noexcept { return writer_ ? &*writer_ : nullptr; }

private:
    const ScenarioDef& def_;
    const PolicySpec& policy_;
    BatchRange range_;
    StoredParams scenario_params_, policy_params_;
    RunRecord rec_;
    std::optional<RunWriter> writer_;
    std::vector<std::uint64_t> stored_;  // sorted
    BatchTally tally_;
};

// Run number of the i-th run still to do when `stored` (sorted) are skipped.
std::uint64_t missing_run(std::uint64_t first, const std::vector<std::uint64_t>& stored,
                          std::size_t i);

}  // namespace seqalloc
