// app/report_failures.hpp — the robot-failure section of `seqalloc report` (issue 16,
// docs/results.md "Robot failures"): every configuration whose scenario has failures on (mtbf
// > 0 or a scripted list), beside the no-failure runs on the same pipelines: same run number,
// policy and options, robots, and every other scenario parameter equal (all run_param rows
// but mtbf, failures, repair and failure_work), so every difference is paired.
//
//   auto rows = load_failure_rows("results/failures.db", "failures");
//   std::string md = failure_markdown(rows);              // "" when there are none
//   for (const FailurePlot& p : failure_plots(rows)) ...  // NAME.dat and the gnuplot body
#pragma once
#include <string>
#include <vector>

#include "app/gnuplot.hpp"

namespace seqalloc::cli {

struct FailureRow {
    std::string scenario, scenario_hash, policy, policy_config;
    std::string label;            // the policy with its options in brackets
    std::string failures, work;   // the scripted list (none) and failure_work (lost | kept)
    double mtbf = 0, repair = 0;  // time steps (0: none drawn / never repaired)
    int robots = 0;
    long long runs = 0, failed = 0;  // every run; those with status failed
    long long ok = 0;                // ok runs: the completion time is over these
    double mean = 0, sd = 0;         // completion time of the ok runs
    long long paired = 0;            // ok runs with an ok no-failure run on the same pipeline
    double base_mean = 0;            // those no-failure runs' mean completion time
    double diff = 0, diff_sd = 0;    // failure - no failure, per pipeline
    double failures_run = 0;         // means per run over every run (ok or not)
    double tasks_lost = 0, work_lost = 0, splits = 0;
    double split_mean = 0;  // mean duration of a split (split_steps / splits)
    double split_max = 0;   // the longest split of any run
    double bound = 0;       // mean failure bound (NaN when no run has one)
};

// The failure configurations of `db_path` (of `campaign` only unless empty), sorted by
// scenario, robots, policy, scripted list, mtbf, repair. Any schema version (1-4 have none).
std::vector<FailureRow> load_failure_rows(const std::string& db_path, const std::string& campaign);

std::string failure_markdown(const std::vector<FailureRow>& rows);

using FailurePlot = PlotFile;
// Completion time against mtbf (drawn failures only, no scripted list), one figure per policy
// with two or more mtbf values: failure_mtbf_1, failure_mtbf_2, ... in report order.
std::vector<FailurePlot> failure_plots(const std::vector<FailureRow>& rows);

}  // namespace seqalloc::cli
