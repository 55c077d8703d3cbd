// app/report_optimum.hpp — the "Distance to the optimum" section of `seqalloc report`
// (docs/results.md "Distance to the optimum"): how far each configuration's ok runs are from
// their run's proven lower bound `instance` (table A), and from the schedule `seqalloc optimum`
// found for the same run (policy `optimum`, same scenario hash, seed and run number: the same
// loads; table B), with a figure of the gap to the optimum against n_s per robot count.
//
//   OptimumSection s = load_optimum_section("results/optimum.db", "");
//   std::string md = optimum_markdown(s);                 // "" when both tables are empty
//   for (const OptimumPlot& p : optimum_plots(s)) ...     // NAME.dat and the gnuplot body
//
// results/queries/optimum_table.sql gives table B's numbers (tests/test_report.cpp checks).
#pragma once
#include <string>
#include <vector>

#include "app/gnuplot.hpp"

namespace seqalloc::cli {

// The policy name of the runs `seqalloc optimum` stores.
inline constexpr const char* kOptimumPolicy = "optimum";

// Table A: one configuration's ok runs that have an `instance` bound.
struct InstanceGapRow {
    std::string scenario, scenario_hash, policy, policy_config;
    std::string label;  // the policy with its options in brackets
    int robots = 0, segments = 0;
    long long runs = 0;
    double mean = 0, bound = 0;   // completion time, instance bound
    double gap = 0, gap_pct = 0;  // completion - bound; its mean share of the bound (%)
    double at_bound = 0;          // runs with completion <= bound + 1e-9 (%)
};

// Table B: one configuration's ok runs paired with the optimum run of the same pipeline.
struct OptimumGapRow {
    std::string scenario, scenario_hash, policy, policy_config;
    std::string label;
    int robots = 0, segments = 0;
    long long pairs = 0, proven = 0;  // pairs; of which the optimum is proven (`proven` = 1)
    double optimum = 0, mean = 0;     // over every pair: optimum's and the run's completion
    double gap = 0, gap_pct = 0;      // over the proven pairs (NaN without any)
    double optimal = 0;               // proven pairs with completion <= optimum + 1e-9 (%)
    double instance = 0;              // the runs' instance bound, over pairs with one (NaN: none)
    double tightness = 0;             // optimum - instance bound, over those pairs
};

struct OptimumSection {
    std::vector<InstanceGapRow> instance;
    std::vector<OptimumGapRow> optimum;
    bool empty() const { return instance.empty() && optimum.empty(); }
};

// Both tables for `db_path` (the runs of `campaign` only unless it is empty), sorted by
// scenario, robots, n_s, then greedy, dqn, rollout, others, optimum. Empty for a file of
// schema version 1 or 2 (which has no per-run bounds).
OptimumSection load_optimum_section(const std::string& db_path, const std::string& campaign);

std::string optimum_markdown(const OptimumSection& section);

using OptimumPlot = PlotFile;
// Mean gap to the optimum (%, proven pairs) against n_s, one figure per robot count
// (optimum_gap_rN), one line per scenario name and policy with its options.
std::vector<OptimumPlot> optimum_plots(const OptimumSection& section);

}  // namespace seqalloc::cli
