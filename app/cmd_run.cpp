// seqalloc run — N Monte Carlo runs of one policy on one scenario, every run stored.
#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <array>
#include <cmath>
#include <exception>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "app/rounding.hpp"
#include "app/run_writer.hpp"
#include "core/config/scenario_io.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/runtime/batch_runner.hpp"
#include "results/db_files.hpp"
#include "results/merge.hpp"
#include "results/result_store.hpp"

namespace seqalloc::cli {

namespace {
struct Stats {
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
}  // namespace

namespace {
// The robot-failure figures of every run (ok or not), when the scenario has failures on.
struct FailureTally {
    Stats failures, repairs, tasks_lost, tasks_released, work_lost, splits, split_steps;
    double split_max = 0;  // the longest split of any run
    void add(const FailureStats& f) {
        failures.add(static_cast<double>(f.failures));
        repairs.add(static_cast<double>(f.repairs));
        tasks_lost.add(f.tasks_lost);
        tasks_released.add(static_cast<double>(f.tasks_released));
        work_lost.add(f.work_lost_steps);
        splits.add(static_cast<double>(f.splits));
        split_steps.add(f.split_steps);
        split_max = std::max(split_max, f.split_max_steps);
    }
    // The mean duration of a split (NaN without one).
    double split_mean() const { return splits.sum > 0 ? split_steps.sum / splits.sum : NAN; }
};

// Runs by how they ended (RunStatus order: ok, timeout, stalled, failed). The completion time
// and the wait are over the ok runs only: a run that timed out, stalled or failed (a task
// lost) did not finish the pipeline, so its end time is no completion time.
struct Tally {
    explicit Tally(bool on) : failures_on(on) {}
    bool failures_on;  // the scenario has failures on: `failed` is counted and printed
    Stats completion, wait;
    // Over the ok runs that have an instance bound (none with failures): the bound, the
    // completion / bound ratio, and how many runs met it (they are optimal).
    Stats instance, ratio;
    std::size_t at_instance = 0;
    void add_instance(double done_at, double bound) {
        if (!std::isfinite(bound) || bound <= 0) return;
        instance.add(bound);
        ratio.add(done_at / bound);
        if (done_at <= bound + 1e-9) ++at_instance;
    }
    std::array<std::size_t, 4> by_status{};
    FailureTally failure;
    std::size_t not_ok() const { return by_status[1] + by_status[2] + by_status[3]; }
    std::string not_ok_text() const {
        std::string text =
            fmt::format("{} timed out (the time cap), {} stalled (no event could change the state)",
                        by_status[1], by_status[2]);
        if (failures_on || by_status[3] > 0)
            text += fmt::format(", {} failed (a task lost or every robot failed)", by_status[3]);
        return text;
    }
};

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
void add_failure_json(nlohmann::json& j, const Tally& t, const LowerBounds& b) {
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

nlohmann::json summary_json(const ScenarioDef& def, const RunRecord& rec, const Tally& t,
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

void print_summary(const ScenarioDef& def, const RunRecord& rec, const Tally& t,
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

// What every stored run of this command shares: scenario, parameters, policy, bounds.
RunRecord run_record(const ScenarioDef& def, const LoadedPolicy& policy,
                     const StoredParams& scenario_params, const StoredParams& policy_params) {
    RunRecord rec;
    rec.scenario = &def;
    rec.scenario_hash = def.hash();
    rec.scenario_params = &scenario_params;
    rec.policy_params = &policy_params;
    rec.policy = policy.library->name();
    rec.policy_version = policy.library->version();
    rec.policy_sha256 = policy.library->sha256();
    rec.policy_path = policy.library->path();
    rec.policy_config = policy.spec.config_text;
    rec.bounds = lower_bounds(def.info(), def.failure_plan());
    return rec;
}

// The run numbers first..first+runs-1 that --db holds for rec's configuration already (none
// with --again or --no-store, or when the file is new): `seqalloc run` does not run them again.
std::vector<std::uint64_t> runs_stored_already(const po::variables_map& vm, const RunRecord& rec,
                                               std::uint64_t first, std::size_t runs) {
    if (vm.count("no-store") || vm.count("again")) return {};
    const std::string path = vm["db"].as<std::string>();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec) || std::filesystem::file_size(path, ec) == 0) return {};
    const auto db = open_read_only(path);
    if (db->execAndGet("SELECT count(*) FROM sqlite_master WHERE name = 'run'").getInt() == 0)
        return {};
    return stored_run_numbers(*db, rec, first, first + runs - 1);
}

// Run number of the i-th run still to do when `stored` (sorted) are skipped: first + i plus the
// stored ones before it (stored[j] - first - j, non-decreasing, is how many are missing before
// stored[j]).
std::uint64_t missing_run(std::uint64_t first, const std::vector<std::uint64_t>& stored,
                          std::size_t i) {
    std::size_t lo = 0, hi = stored.size();
    while (lo < hi) {
        const std::size_t mid = (lo + hi) / 2;
        if (stored[mid] - first - mid <= i)
            lo = mid + 1;
        else
            hi = mid;
    }
    return first + i + lo;
}

// The campaign row of this command's runs; --db is checked here, read only (the writer opens
// the file at the first finished run).
CampaignInfo run_campaign_info(const po::variables_map& vm, const ScenarioDef& def,
                               const RunRecord& rec, std::size_t runs) {
    CampaignInfo info;
    info.name = fmt::format("run {} {} x{}", def.name, rec.policy, runs);
    if (vm.count("campaign-name")) {
        info.name = vm["campaign-name"].as<std::string>();
        if (info.name.empty()) throw InputError("--campaign-name: must not be empty");
    }
    info.kind = "run";
    info.command_line = command_line();
    if (vm.count("scenario")) info.source_text = read_file(vm["scenario"].as<std::string>());
    check_store_target(vm["db"].as<std::string>());
    return info;
}

// The database side of the runs (none with --no-store); --db is checked here.
std::optional<RunWriter> run_writer(const po::variables_map& vm, const ScenarioDef& def,
                                    const RunRecord& rec, std::size_t runs) {
    if (vm.count("again") && vm.count("no-store"))
        throw InputError("--again: stores runs again; with --no-store nothing is stored");
    if (vm.count("no-store")) return std::nullopt;
    return std::optional<RunWriter>(std::in_place, vm["db"].as<std::string>(),
                                    run_campaign_info(vm, def, rec, runs), vm.count("again") != 0);
}

// Every run asked for is stored already: nothing to run (exit 0).
int print_all_stored(const ScenarioDef& def, const RunRecord& rec, const RunWriter& writer,
                     std::uint64_t first, std::size_t runs, int threads, bool json) {
    if (json)
        print_json(summary_json(def, rec, Tally(def.failure.on()), 0, threads, 0, &writer, runs));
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
    const RunRange range = parse_run_range(vm, 100'000'000);
    const std::size_t runs = range.runs;
    const std::uint64_t first = range.first;
    const int threads =
        static_cast<int>(parse_integer("threads", vm["threads"].as<std::string>(), 1, 256));
    const bool json = vm.count("json") != 0;
    LoadedPolicy policy = load_policy(vm, def);

    const StoredParams scenario_params = stored_params(def);
    const StoredParams policy_params = policy_file_params(*policy.library, policy.spec.config);
    RunRecord rec = run_record(def, policy, scenario_params, policy_params);
    std::optional<RunWriter> writer = run_writer(vm, def, rec, runs);
    const std::vector<std::uint64_t> stored = runs_stored_already(vm, rec, first, runs);
    const std::size_t skipped = stored.size(), todo = runs - skipped;
    if (todo == 0) return print_all_stored(def, rec, *writer, first, runs, threads, json);

    BatchRunner runner({def}, {policy.spec}, threads);
    Tally tally(def.failure.on());
    const double t0 = now_seconds();
    Progress progress("run", todo, !json && !vm.count("quiet") && todo >= 1000);
    // Jobs are made as workers take them: memory does not grow with --runs.
    runner.run(
        todo,
        [first, &stored](std::size_t i) {
            return Job{0, 0, missing_run(first, stored, i)};
        },
        [&](const JobResult& r) {
            ++tally.by_status[static_cast<std::size_t>(r.result.status)];
            if (r.result.status == RunStatus::ok) {
                tally.completion.add(r.result.completion_steps);
                tally.wait.add(r.result.wait_steps);
                tally.add_instance(r.result.completion_steps, r.instance_bound);
            }
            if (tally.failures_on) tally.failure.add(r.result.failure);
            if (writer) {
                rec.run_number = r.job.run_number;
                rec.result = r.result;
                rec.wall_time_s = r.wall_time_s;
                rec.instance_bound = r.instance_bound;
                writer->add(rec);
            }
        },
        [&](std::size_t done, std::size_t) { progress.update(done); });
    if (writer) writer->flush();
    progress.finish();
    const double rate = todo / std::max(now_seconds() - t0, 1e-9);
    const RunWriter* w = writer ? &*writer : nullptr;
    if (json)
        print_json(summary_json(def, rec, tally, todo, threads, rate, w, skipped));
    else
        print_summary(def, rec, tally, first, todo, threads, rate, w, skipped);
    if (tally.completion.n == 0) {
        std::cerr << fmt::format("seqalloc run: no run finished: {}\n", tally.not_ok_text());
        return kExitFailure;
    }
    return kExitOk;
}

}  // namespace seqalloc::cli
