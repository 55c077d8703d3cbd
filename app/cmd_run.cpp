// seqalloc run — N Monte Carlo runs of one policy on one scenario, every run stored.
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <exception>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "app/rounding.hpp"
#include "core/config/scenario_io.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "results/result_store.hpp"
#include "results/run_batch.hpp"

namespace seqalloc::cli {

namespace {

void add_run_options(po::options_description& desc) {
    add_run_range_options(desc, "20", "number of Monte Carlo runs");
    // clang-format off
    desc.add_options()
        ("threads", po::value<std::string>()->default_value("1"),
         "worker threads (results do not depend on it)")
        ("again", "store runs that --db holds already again (scalar attempt = 2, 3, ...); "
         "without it they are skipped")
        ("campaign-name", po::value<std::string>(),
         "the campaign row's name (export --campaign); default \"run SCENARIO POLICY xRUNS\"");
    // clang-format on
    add_common_options(desc, "SQLite results database", "simulate only; write nothing",
                       "scenario (INI keys; flags override the file)");
}

nlohmann::json json_number(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// The failure keys of the --json summary (failures on only): means per run over every run.
void add_failure_json(nlohmann::json& j, const BatchTally& t, const LowerBounds& b) {
    const FailureTally& f = t.failure;
    j["runs_by_status"]["failed"] = t.by_status[3];
    j["bounds"]["failure"] = json_number(b.failure);
    j["failure"] = {
        {"runs", f.failures.n},
        {"failures_mean", json_number(f.failures.mean())},
        {"repairs_mean", json_number(f.repairs.mean())},
        {"tasks_lost_mean", json_number(f.tasks_lost.mean())},
        {"tasks_released_mean", json_number(f.tasks_released.mean())},
        {"work_lost_steps_mean", json_number(f.work_lost.mean())},
        {"splits_mean", json_number(f.splits.mean())},
        {"split_steps_mean", json_number(f.split_steps.mean())},
        {"split_duration_mean", json_number(f.split_mean())},
        {"split_max_steps", f.split_max},
    };
}

nlohmann::json summary_json(const ScenarioDef& def, const RunRecord& rec, const BatchTally& t,
                            std::size_t runs, int threads, double rate, const RunWriter* writer,
                            std::size_t skipped) {
    const LowerBounds& b = rec.bounds;
    const auto number = json_number;
    nlohmann::json j = {
        {"scenario", def.name},
        {"scenario_hash", rec.scenario_hash},
        {"policy", rec.policy},
        {"policy_config", rec.policy_config},
        {"seed", def.seed},
        {"policy_version", rec.policy_version},
        {"robots", def.model.robots},
        {"runs", runs},
        {"runs_not_ok", t.not_ok()},
        {"runs_by_status",
         {{"ok", t.by_status[0]}, {"timeout", t.by_status[1]}, {"stalled", t.by_status[2]}}},
        {"mean", number(t.completion.mean())},
        {"sd", t.completion.sd()},
        {"min", number(t.completion.min)},
        {"max", number(t.completion.max)},
        {"wait_steps_mean", number(t.wait.mean())},
        {"bounds", {{"ideal", b.ideal}, {"greedy", b.greedy}, {"dqn", b.dqn}}},
        {"runs_per_second", rate},
        {"threads", threads},
        {"db", writer ? nlohmann::json(writer->path()) : nlohmann::json(nullptr)},
        {"campaign_id", writer ? writer->campaign_id() : 0},
        {"runs_skipped", skipped},
    };
    if (t.instance.n > 0)
        j["instance"] = {{"bound_mean", t.instance.mean()},
                         {"ratio_mean", t.ratio.mean()},
                         {"gap_mean", t.completion.mean() - t.instance.mean()},
                         {"runs_at_bound", t.at_instance}};
    if (t.failures_on) add_failure_json(j, t, b);
    return j;
}

// The summary's failure line: means per run over every run (ok or not).
std::string failure_line(const FailureTally& f) {
    const std::string each = f.splits.sum > 0 ? fmt::format(" (each {:.1f}, longest {:.1f})",
                                                            f.split_mean(), f.split_max)
                                              : "";
    return fmt::format(
        "  failures          {:.2f} a run ({:.2f} repaired), {:.2f} tasks lost, {:.1f} work steps "
        "lost, {:.2f} splits, {:.1f} split steps{} (means over all {} runs)\n",
        f.failures.mean(), f.repairs.mean(), f.tasks_lost.mean(), f.work_lost.mean(),
        f.splits.mean(), f.split_steps.mean(), each, f.failures.n);
}

void print_summary(const ScenarioDef& def, const RunRecord& rec, const BatchTally& t,
                   std::uint64_t first, std::size_t runs, int threads, double rate,
                   const RunWriter* writer, std::size_t skipped) {
    const LowerBounds& b = rec.bounds;
    std::cout << fmt::format("{}: policy {} {}, {} robots, runs {}..{} (seed {}), {} thread{}\n",
                             def.name, rec.policy, rec.policy_version, def.model.robots, first,
                             first + runs + skipped - 1, def.seed, threads,
                             threads == 1 ? "" : "s");
    if (skipped > 0)
        std::cout << fmt::format(
            "  skipped           {} runs stored in {} already (--again stores them again); the "
            "lines below are over the {} runs simulated now\n",
            skipped, writer ? writer->path() : std::string(), runs);
    // With failures on, the lines say which runs they are over (without, unchanged).
    const std::string over =
        t.failures_on ? fmt::format("   ({} ok runs)", t.completion.n) : std::string();
    if (t.completion.n > 0)
        std::cout << fmt::format(
            "  completion time   {:.1f} +- {:.1f} (sd)   min {:.0f}   max {:.0f}{}\n",
            t.completion.mean(), t.completion.sd(), t.completion.min, t.completion.max, over);
    else
        std::cout << "  completion time   no run finished\n";
    std::cout << fmt::format("  lower bounds      ideal {:.1f}   greedy {:.1f}   dqn {:.1f}{}\n",
                             tenths(b.ideal), tenths(b.greedy), tenths(b.dqn),
                             t.failures_on && !std::isnan(b.failure)
                                 ? fmt::format("   failure {:.1f}", tenths(b.failure))
                                 : std::string());
    if (t.instance.n > 0)
        std::cout << fmt::format(
            "  instance bound    {:.1f} (mean of each run's proven bound)   completion / instance "
            "{:.3f}   {} run{} at the bound (optimal)\n",
            t.instance.mean(), t.ratio.mean(), t.at_instance, t.at_instance == 1 ? "" : "s");
    if (t.wait.n > 0)
        std::cout << fmt::format(
            "  connectivity wait {:.1f} robot-steps per run (eq. 4 bound on xi: {:.1f})\n",
            t.wait.mean(), tenths(b.xi_greedy));
    if (t.failures_on) std::cout << failure_line(t.failure);
    if (t.not_ok())
        std::cout << fmt::format(
            "  WARNING: {} of {} runs did not finish and are left out above: {}\n", t.not_ok(),
            runs, t.not_ok_text());
    if (writer)
        std::cout << fmt::format(
            "  stored            {} runs in {} (campaign {}), {:.0f} runs/s{}\n", writer->stored(),
            writer->path(), writer->campaign_id(), rate,
            writer->skipped() ? fmt::format(" ({} stored meanwhile by "
                                            "another process: not again)",
                                            writer->skipped())
                              : std::string());
    else
        std::cout << fmt::format("  not stored        {:.0f} runs/s\n", rate);
}
}  // namespace

// Every run asked for is stored already: nothing to run (exit 0).
int print_all_stored(const ScenarioDef& def, const RunRecord& rec, const RunWriter& writer,
                     std::uint64_t first, std::size_t runs, int threads, bool json) {
    if (json)
        print_json(
            summary_json(def, rec, BatchTally(def.failure.on()), 0, threads, 0, &writer, runs));
    else
        std::cout << fmt::format(
            "{}: policy {}, runs {}..{}: all {} stored in {} already; nothing run (--again "
            "stores them again)\n",
            def.name, rec.policy, first, first + runs - 1, runs, writer.path());
    return kExitOk;
}

int cmd_run(const std::vector<std::string>& args) {
    po::options_description desc("run options");
    add_run_options(desc);
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm,
            "seqalloc run --scenario FILE --policy P [--robots N] [--runs N] [--seed S] "
            "[--threads N] [--db F] [--json]",
            "Runs N Monte Carlo runs; run r draws its task field from the streams of\n"
            "(seed, r), so two policies with one seed meet the same pipelines, and results\n"
            "do not depend on --threads. Every run, its parameters and its three lower\n"
            "bounds are stored whole (committed in batches every 0.5 s); prints mean +- sd\n"
            "of the completion time (over the ok runs) beside the bounds. Exits 1 when no\n"
            "run finished (every run timed out, stalled or failed). Runs --db holds already\n"
            "(same scenario, seed, policy, options, run number) are skipped, and the summary is\n"
            "over the runs simulated now; --again stores them again (scalar attempt = 2, ...)."))
        return kExitOk;

    // Everything is checked before anything is opened for writing.
    const ScenarioDef def = scenario_from(vm);
    const BatchRange range =
        parse_batch_range(vm["runs"].as<std::string>(), vm["first-run"].as<std::string>(),
                          vm["threads"].as<std::string>());
    const bool json = vm.count("json") != 0;
    const LoadedPolicy policy = load_policy(vm, def);
    if (vm.count("again") && vm.count("no-store"))
        throw InputError("--again: stores runs again; with --no-store nothing is stored");
    std::optional<BatchStore> store;
    if (!vm.count("no-store")) {
        store.emplace();
        store->db = vm["db"].as<std::string>();
        store->again = vm.count("again") != 0;
        if (vm.count("campaign-name")) store->campaign_name = vm["campaign-name"].as<std::string>();
        store->command_line = command_line();
        if (vm.count("scenario")) store->scenario_file = vm["scenario"].as<std::string>();
    }
    RunBatch batch(def, policy.spec, range, std::move(store));
    const std::size_t skipped = batch.skipped(), todo = batch.todo(), runs = range.runs;
    const int threads = range.threads;
    if (todo == 0)
        return print_all_stored(def, batch.record(), *batch.writer(), range.first, runs, threads,
                                json);

    Progress progress("run", todo, !json && !vm.count("quiet") && todo >= 1000);
    const double rate = batch.run([&](std::size_t done) { progress.update(done); });
    progress.finish();
    const BatchTally& tally = batch.tally();
    if (json)
        print_json(
            summary_json(def, batch.record(), tally, todo, threads, rate, batch.writer(), skipped));
    else
        print_summary(def, batch.record(), tally, range.first, todo, threads, rate, batch.writer(),
                      skipped);
    if (tally.completion.n == 0) {
        std::cerr << fmt::format("seqalloc run: no run finished: {}\n", tally.not_ok_text());
        return kExitFailure;
    }
    return kExitOk;
}

}  // namespace seqalloc::cli
