// app/report.hpp — the paper's figures (Figs. 9–13) as a table of specifications, drawn from
// the views of results/schema.sql.
//
// Every figure is a row of kBarFigures or kBoundFigures; the numbers come from the `summary`
// and `summary_bounds` views, evaluated over an in-memory copy of the runs in scope (all, or
// one campaign's), so the report and a user's SQL use the same formulas.
//
//   auto groups = load_report_groups("results/paper/paper.db", "paper");
//   ReportFiles files = write_report(groups, "docs/figures", header, find_program("gnuplot"));
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/report_failures.hpp"
#include "app/report_optimum.hpp"
#include "app/report_scaling.hpp"

namespace seqalloc::cli {

// One configuration: scenario (by hash), policy with its options, robot count.
struct ReportGroup {
    std::string scenario, scenario_hash, policy, policy_config;
    std::string label;  // the policy, plus what tells it apart from others in the same figure
    int robots = 0;
    long long n = 0;
    double mean = 0, sd = 0;                // completion time over the group's ok runs
    double ideal = 0, greedy = 0, dqn = 0;  // mean lower bounds, eqs. (2), (3), (13)
    int high_tasks = 0;                     // n_sh = n_s / l_sens
    // Paired with greedy on the same pipelines (same scenario hash, seed and run number: common
    // random numbers): T - T_greedy per pair, its mean, sd and 95 % t-interval of the mean.
    long long pairs = 0;
    double diff_mean = 0, diff_sd = 0, diff_lo = 0, diff_hi = 0;
};

struct TInterval {
    double mean = 0, sd = 0, lo = 0, hi = 0;  // lo = hi = mean below two values
};
// The 95 % t-interval of the mean of `x`: mean ± t(0.975, n - 1) · sd / √n.
TInterval t_interval(const std::vector<double>& x);

// Groups of the ok runs of `db_path` (only those of `campaign` unless it is empty), in report
// order: scenario, robots, then greedy, dqn, rollout, others. Throws InputError for a database
// that is not a seqalloc one, or a campaign with no runs in it.
std::vector<ReportGroup> load_report_groups(const std::string& db_path,
                                            const std::string& campaign);

struct ReportFiles {
    std::vector<std::string> written;  // every file written, data and scripts included
    std::vector<std::string> missing;  // figures without runs in scope
    std::vector<std::string> failed;   // figures gnuplot could not draw (see NAME.gp.log)
};

// Writes NAME.dat and NAME.gp per figure, NAME.svg and NAME.png when `gnuplot` is given, and
// report.md (which opens with `header`) into `out`; the partitioned rollout's section and
// figures when `scaling` has rows (load_scaling_rows), the robot-failure section and figures
// when `failures` has rows (load_failure_rows), "Distance to the optimum" and its figures when
// `optimum` has rows (load_optimum_section).
ReportFiles write_report(const std::vector<ReportGroup>& groups, const std::filesystem::path& out,
                         const std::string& header,
                         const std::optional<std::filesystem::path>& gnuplot,
                         const std::vector<ScalingRow>& scaling = {},
                         const std::vector<FailureRow>& failures = {},
                         const OptimumSection& optimum = {});

}  // namespace seqalloc::cli
