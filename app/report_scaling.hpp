// app/report_scaling.hpp — the partitioned rollout's tables and figures (`seqalloc report`,
// docs/rollout.md "The partitioned rollout"): every configuration of rollout runs with
// partition=groups beside its base policy's runs on the same pipelines (same scenario
// parameters, same run numbers), so every difference is paired.
//
//   auto rows = load_scaling_rows("results/scaling.db", "scaling");
//   std::string md = scaling_markdown(rows);          // "" when there are none
//   for (const ScalingPlot& p : scaling_plots(rows)) ...   // NAME.dat and the gnuplot body
#pragma once
#include <string>
#include <vector>

#include "app/gnuplot.hpp"

namespace seqalloc::cli {

struct ScalingRow {
    std::string scenario_hash, base, sandbox, comm;  // sandbox: local | full
    std::string options;  // the rollout's other options ("horizon=32 samples=4"), "" for none
    double p0 = 0, loss_rate = 0;
    int robots = 0;
    long long n = 0;                 // ok runs
    double mean = 0, sd = 0;         // completion time
    long long paired = 0;            // runs with a base run on the same pipeline
    double base_mean = 0;            // of those base runs
    double diff = 0, diff_sd = 0;    // rollout - base, per pipeline
    double extra_refused = 0;        // refused proposals a run, less the base's (paired)
    double rounds = 0;               // decision rounds a run
    double decisions = 0;            // decisions a round
    double wall_run_ms = 0;          // wall time a run
    double wall_round_us = 0;        // wall time a round (run wall time / rounds)
    double wall_decision_us = 0;     // wall time a decision
    double latency = 0;              // mean round latency, time steps (comm chain | aloha)
    double base_latency = 0;         // the same for the paired base runs
    double messages = 0, bytes = 0;  // a round
    double stale = 0;                // stale decisions a run
};

// Option `key` of a stored policy_config ("a=1;b=2"), `fallback` when it has none.
std::string policy_option(const std::string& config, const std::string& key,
                          const std::string& fallback = "");

// A label for people: the policy, then its options in brackets, a file option (a model) by its
// file name without folder or extension: "rollout (base dqn, model dqn_case1)". The full
// configuration goes to the figures' data files.
std::string config_label(const std::string& policy, const std::string& config);

// The partitioned runs of `db_path` (of `campaign` only unless empty), one row per scenario,
// options and robot count, sorted by comm, loss, base, sandbox, robots, p0.
std::vector<ScalingRow> load_scaling_rows(const std::string& db_path, const std::string& campaign);

std::string scaling_markdown(const std::vector<ScalingRow>& rows);

using ScalingPlot = PlotFile;
std::vector<ScalingPlot> scaling_plots(const std::vector<ScalingRow>& rows);

}  // namespace seqalloc::cli
