// seqalloc run — N Monte Carlo runs of one policy on one scenario, every run stored.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "core/batch_runner.hpp"
#include "core/lower_bounds.hpp"
#include "core/scenario_io.hpp"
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
    double sd() const { return n > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1))) : 0.0; }
};
}  // namespace

std::unique_ptr<ResultStore> open_store(const std::string& path) {
    try {
        const auto parent = std::filesystem::path(path).parent_path();
        if (!parent.empty()) std::filesystem::create_directories(parent);
        return std::make_unique<ResultStore>(path);
    } catch (const std::exception& e) {
        throw InputError(fmt::format("--db {}: cannot open: {}", path, e.what()));
    }
}

int cmd_run(const std::vector<std::string>& args) {
    po::options_description desc("run options");
    desc.add_options()
        ("runs", po::value<std::string>()->default_value("20"), "number of Monte Carlo runs")
        ("first-run", po::value<std::string>()->default_value("0"), "number of the first run (runs are first-run, first-run+1, ...)")
        ("threads", po::value<std::string>()->default_value("1"), "worker threads (results do not depend on it)")
        ("db", po::value<std::string>()->default_value("results/seqalloc.db"), "SQLite results database")
        ("no-store", "simulate only; write nothing")
        ("json", "print one JSON object instead of the text summary")
        ("quiet,q", "no progress line");
    add_policy_options(desc);
    po::options_description scen("scenario (INI keys; flags override the file)");
    add_scenario_options(scen);
    desc.add(scen);
    po::variables_map vm;
    if (parse_or_help(args, desc, vm,
                      "seqalloc run --scenario FILE --policy P [--robots N] [--runs N] [--seed S] [--threads N] [--db F] [--json]",
                      "Runs N Monte Carlo runs; run r draws its task field from the streams of (seed, r), so two\n"
                      "policies with one seed meet the same pipelines, and results do not depend on --threads.\n"
                      "Every run, its parameters and its three lower bounds go to the database in one transaction;\n"
                      "prints mean +- sd of the completion time beside the bounds."))
        return kExitOk;

    // Everything is checked before anything is opened for writing.
    const ScenarioDef def = scenario_from(vm);
    const auto runs = static_cast<std::size_t>(parse_integer("runs", vm["runs"].as<std::string>(), 1, 100'000'000));
    const auto first = static_cast<std::uint64_t>(
        parse_integer("first-run", vm["first-run"].as<std::string>(), 0, (1LL << 62)));
    const int threads = static_cast<int>(parse_integer("threads", vm["threads"].as<std::string>(), 1, 256));
    const bool json = vm.count("json") != 0;
    const bool store_runs = vm.count("no-store") == 0;
    LoadedPolicy policy = load_policy(vm);

    const LowerBounds bounds = lower_bounds(def.info());
    std::unique_ptr<ResultStore> store;
    if (store_runs) store = open_store(vm["db"].as<std::string>());

    BatchRunner runner({def}, {policy.spec}, threads);
    std::vector<Job> jobs(runs);
    for (std::size_t i = 0; i < runs; ++i) jobs[i] = Job{0, 0, first + i};

    Stats completion, wait;
    std::size_t not_ok = 0;
    const double t0 = now_seconds();
    std::optional<ResultStore::Tx> tx;
    std::int64_t campaign_id = 0;
    RunRecord rec;
    rec.scenario = &runner.scenarios()[0];
    rec.scenario_hash = def.hash();
    const auto scenario_params = def.params();
    rec.scenario_params = &scenario_params;
    rec.policy = policy.library->name();
    rec.policy_version = policy.library->version();
    rec.policy_sha256 = policy.library->sha256();
    rec.policy_config = policy.spec.config_text;
    rec.bounds = bounds;
    if (store) {
        tx.emplace(store->begin());
        CampaignInfo info;
        info.name = fmt::format("run {} {} x{}", def.name, rec.policy, runs);
        info.kind = "run";
        info.command_line = command_line();
        if (vm.count("scenario")) info.source_text = read_file(vm["scenario"].as<std::string>());
        campaign_id = store->add_campaign(info);
    }
    Progress progress("run", runs, !json && !vm.count("quiet") && runs >= 1000);
    runner.run(
        jobs,
        [&](const JobResult& r) {
            if (r.result.status == RunStatus::ok) {
                completion.add(r.result.completion_steps);
                wait.add(r.result.wait_steps);
            } else {
                ++not_ok;
            }
            if (store) {
                rec.run_number = r.job.run_number;
                rec.result = r.result;
                rec.wall_time_s = r.wall_time_s;
                store->add_run(campaign_id, rec);
            }
        },
        [&](std::size_t done, std::size_t) { progress.update(done); });
    if (tx) tx->commit();
    progress.finish();
    const double elapsed = now_seconds() - t0;
    const double rate = runs / std::max(elapsed, 1e-9);

    if (json) {
        nlohmann::json j = {
            {"scenario", def.name},
            {"policy", rec.policy},
            {"policy_version", rec.policy_version},
            {"robots", def.model.robots},
            {"runs", runs},
            {"runs_not_ok", not_ok},
            {"mean", completion.mean()},
            {"sd", completion.sd()},
            {"min", completion.min},
            {"max", completion.max},
            {"wait_steps_mean", wait.mean()},
            {"bounds", {{"ideal", bounds.ideal}, {"greedy", bounds.greedy}, {"dqn", bounds.dqn}}},
            {"runs_per_second", rate},
            {"threads", threads},
            {"db", store ? nlohmann::json(store->path()) : nlohmann::json(nullptr)},
            {"campaign_id", campaign_id},
        };
        std::cout << j.dump() << "\n";
        return kExitOk;
    }
    std::cout << fmt::format("{}: policy {} {}, {} robots, runs {}..{} (seed {}), {} thread{}\n", def.name, rec.policy,
                             rec.policy_version, def.model.robots, first, first + runs - 1, def.seed, threads,
                             threads == 1 ? "" : "s")
              << fmt::format("  completion time   {:.1f} +- {:.1f} (sd)   min {:.0f}   max {:.0f}\n", completion.mean(),
                             completion.sd(), completion.min, completion.max)
              << fmt::format("  lower bounds      ideal {:.1f}   greedy {:.1f}   dqn {:.1f}\n", bounds.ideal,
                             bounds.greedy, bounds.dqn)
              << fmt::format("  connectivity wait {:.1f} robot-steps per run (eq. 4 bound on xi: {:.1f})\n", wait.mean(),
                             bounds.xi_greedy);
    if (not_ok) std::cout << fmt::format("  WARNING: {} runs did not finish (timeout or stalled), left out above\n", not_ok);
    if (store)
        std::cout << fmt::format("  stored            {} runs in {} (campaign {}), {:.0f} runs/s\n", runs, store->path(),
                                 campaign_id, rate);
    else
        std::cout << fmt::format("  not stored        {:.0f} runs/s\n", rate);
    return kExitOk;
}

}  // namespace seqalloc::cli
