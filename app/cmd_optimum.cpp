// seqalloc optimum — the exact clairvoyant optimum of small pipelines, each run stored.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "core/base/key_table.hpp"
#include "core/campaign/campaign.hpp"
#include "core/config/scenario_io.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/optimum/optimum.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "results/result_store.hpp"
#include "results/run_writer.hpp"

namespace seqalloc::cli {

namespace {

constexpr const char* kUsage =
    "seqalloc optimum --scenario FILE [--runs N] [--first-run R] [--seed S] [--time-limit S] "
    "[--incumbent P] [--db F] [--json] [--no-store] [-q]";
constexpr const char* kDetails =
    "Solves the pipelines of runs R, R+1, ... exactly: a depth-first branch and bound over\n"
    "copies of the kernel's own simulation, branching at every decision over the actions the\n"
    "kernel accepts (hold included), with the realised loads known to the search (clairvoyant:\n"
    "no policy can do better, docs/optimum.md). The first incumbent is --incumbent's run\n"
    "(greedy by default). Every schedule is replayed through the kernel (Simulation::run) and\n"
    "must give the search's completion time, else exit 1.\n"
    "Limits: the search is exponential; it is meant for n_s of a few dozen segments and 2-4\n"
    "robots, ideal decisions (comm = ideal) and no robot failures. A search that reaches\n"
    "--time-limit stops with proven = 0, the best schedule found and a proven lower bound\n"
    "(the incumbent's run is not counted in the limit; with --incumbent none a stopped search\n"
    "may keep a schedule worse than greedy's). A search also stops when its levels would hold\n"
    "more than 2 GiB of simulation copies. Each run is committed as soon as it is solved.\n"
    "Stored per run (policy `optimum`, version 1): the replay's figures, lower_bound\n"
    "`optimum` (the proven lower bound: the optimum itself when proven) and `instance`,\n"
    "scalars `proven` (0|1), `search_nodes`, `search_seconds`.";

struct Options {
    std::size_t runs = 10;
    std::uint64_t first = 0;
    double time_limit = 60;
    std::string incumbent = "greedy";
    bool json = false, quiet = false;
};

double parse_time_limit(const std::string& text) {
    double v = 0;
    if (keys::parse_real_text(text, v) != keys::Parsed::ok || !(v > 0) || v > 86400)
        throw InputError(fmt::format("--time-limit {}: must be a number of seconds in (0, 86400]",
                                     keys::escaped(text)));
    return v;
}

// The policy whose run is the first incumbent, created now (bad names fail before any write).
PolicyPtr incumbent_policy(const std::string& spec, std::optional<PolicyLibrary>& lib) {
    if (spec == "none") return nullptr;
    // The name is stored in policy_config ("incumbent=...;time_limit=..."): no separators.
    if (spec.find_first_of(";=") != std::string::npos)
        throw InputError(
            fmt::format("--incumbent {}: must not contain ';' or '='", keys::escaped(spec)));
    try {
        lib.emplace(PolicyLibrary::open(spec));
        return lib->create(PolicyConfig{});
    } catch (const std::exception& e) {
        throw InputError(fmt::format("--incumbent {}: {}", keys::escaped(spec), e.what()));
    }
}

struct Row {
    std::uint64_t run = 0;
    OptimumResult r;
};

nlohmann::json row_json(const Row& row) {
    return {{"run", row.run},
            {"completion", row.r.completion},
            {"lower_bound", row.r.lower_bound},
            {"proven", row.r.proven},
            {"stopped_by", row.r.proven        ? ""
                           : row.r.memory_stop ? "memory"
                                               : "time limit"},
            {"nodes", row.r.nodes},
            {"seconds", row.r.seconds},
            {"instance_bound", row.r.instance_bound}};
}

struct Summary {
    std::size_t proven = 0;
    double sum_optimum = 0, sum_completion = 0, sum_seconds = 0;
    void add(const OptimumResult& r) {
        proven += r.proven ? 1 : 0;
        if (r.proven) sum_optimum += r.completion;
        sum_completion += r.completion;
        sum_seconds += r.seconds;
    }
};

void print_text(const ScenarioDef& def, const Options& o, const std::vector<Row>& rows,
                const Summary& s, const RunWriter* writer) {
    std::cout << fmt::format("{}: optimum, {} robots, k = {}, n_s = {}, runs {}..{} (seed {})\n",
                             def.name, def.model.robots, def.reach(), def.model.segments, o.first,
                             o.first + o.runs - 1, def.seed);
    std::cout << "  run  completion     bound  proven        nodes   seconds  instance\n";
    for (const Row& row : rows)
        std::cout << fmt::format("{:>5}  {:>10.0f}  {:>8.0f}  {:>6}  {:>11}  {:>8.2f}  {:>8.1f}\n",
                                 row.run, row.r.completion, row.r.lower_bound,
                                 row.r.proven ? "yes" : "no", row.r.nodes, row.r.seconds,
                                 row.r.instance_bound);
    const double n = static_cast<double>(rows.size());
    std::cout << fmt::format("  proven {} of {}; mean best completion {:.2f}", s.proven,
                             rows.size(), s.sum_completion / n);
    if (s.proven > 0)
        std::cout << fmt::format(", mean optimum {:.2f} (proven runs)",
                                 s.sum_optimum / static_cast<double>(s.proven));
    std::cout << fmt::format("; mean search time {:.2f} s\n", s.sum_seconds / n);
    if (writer)
        std::cout << fmt::format(
            "  stored            {} runs in {} (campaign {}){}\n", writer->stored(), writer->path(),
            writer->campaign_id(),
            writer->skipped() ? fmt::format("; {} stored already, not again", writer->skipped())
                              : std::string());
}

nlohmann::json summary_json(const ScenarioDef& def, const Options& o, const std::vector<Row>& rows,
                            const Summary& s, const RunWriter* writer) {
    nlohmann::json runs = nlohmann::json::array();
    for (const Row& row : rows) runs.push_back(row_json(row));
    const double n = static_cast<double>(rows.size());
    return {{"scenario", def.name},
            {"robots", def.model.robots},
            {"reach", def.reach()},
            {"segments", def.model.segments},
            {"seed", def.seed},
            {"first_run", o.first},
            {"time_limit", o.time_limit},
            {"runs", runs},
            {"proven", s.proven},
            {"mean_completion", s.sum_completion / n},
            {"mean_optimum",
             s.proven > 0 ? nlohmann::json(s.sum_optimum / s.proven) : nlohmann::json(nullptr)},
            {"mean_seconds", s.sum_seconds / n},
            {"db", writer ? nlohmann::json(writer->path()) : nlohmann::json(nullptr)},
            {"campaign_id", writer ? writer->campaign_id() : 0},
            {"runs_skipped", writer ? writer->skipped() : 0}};
}

Options parse_options(const po::variables_map& vm) {
    Options o;
    const RunRange range = parse_run_range(vm, 1'000'000);
    o.runs = range.runs;
    o.first = range.first;
    o.time_limit = parse_time_limit(vm["time-limit"].as<std::string>());
    o.incumbent = vm["incumbent"].as<std::string>();
    o.json = vm.count("json") != 0;
    o.quiet = vm.count("quiet") != 0 || o.json;
    return o;
}

void add_options(po::options_description& desc) {
    add_run_range_options(desc, "10", "number of runs (pipelines)");
    // clang-format off
    desc.add_options()
        ("time-limit", po::value<std::string>()->default_value("60"),
         "seconds per run, in (0, 86400]; a search stopped there reports proven = 0")
        ("incumbent", po::value<std::string>()->default_value("greedy"),
         "policy whose run is the first incumbent (a name or a .so); none: the search's own");
    // clang-format on
    add_output_options(desc, "SQLite results database", "solve only; write nothing",
                       "no progress lines");
    add_scenario_group(desc, "scenario (INI keys; flags override the file)");
}

// One run: its field, the incumbent's schedule, the search, the replay. Throws
// std::runtime_error when the replay disagrees with the search.
Row solve_run(const ScenarioDef& def, const Options& o, std::uint64_t run, Policy* incumbent,
              RunResult& replay) {
    TaskField field;
    field.generate(def.info(), def.seed, run);
    OptimumOptions opt;
    opt.time_limit_s = o.time_limit;
    if (incumbent) {
        RunResult r;
        opt.initial_schedule = record_schedule(def, field, def.seed, run, *incumbent, &r);
        if (r.status == RunStatus::ok)
            opt.initial_completion = r.completion_steps;
        else
            opt.initial_schedule.clear();
    }
    if (!o.quiet) {
        std::cerr << fmt::format("optimum: run {} ...\n", run);
        opt.progress = [run](const OptimumProgress& p) {
            std::cerr << fmt::format(
                "optimum: run {}: {} nodes, {:.0f} s, best {:.0f}, root bound "
                "{:.0f}\n",
                run, p.nodes, p.seconds, p.best, p.root_bound);
        };
    }
    Row row{run, solve_optimum(def, field, def.seed, run, opt)};
    if (!std::isfinite(row.r.completion))
        throw std::runtime_error(fmt::format(
            "run {}: no schedule found{}", run,
            row.r.memory_stop ? " before the search reached its memory budget (2 GiB); give it "
                                "a first schedule: --incumbent greedy"
                              : ""));
    replay = replay_schedule(def, field, def.seed, run, row.r.schedule);
    if (replay.status != RunStatus::ok || replay.completion_steps != row.r.completion)
        throw std::runtime_error(fmt::format(
            "run {}: the replay of the search's schedule gives {} (status {}), the search {}", run,
            replay.completion_steps, to_string(replay.status), row.r.completion));
    return row;
}

}  // namespace

int cmd_optimum(const std::vector<std::string>& args) {
    po::options_description desc("optimum options");
    add_options(desc);
    po::variables_map vm;
    if (parse_or_help(args, desc, vm, kUsage, kDetails)) return kExitOk;

    // Everything is checked before anything is opened for writing.
    const ScenarioDef def = scenario_from(vm);
    check_optimum_scenario(def);
    const Options o = parse_options(vm);
    std::optional<PolicyLibrary> lib;
    PolicyPtr incumbent = incumbent_policy(o.incumbent, lib);

    const StoredParams scenario_params = stored_params(def);
    RunRecord rec;
    rec.scenario = &def;
    rec.scenario_hash = def.hash();
    rec.scenario_params = &scenario_params;
    // Constructed, then moved in: GCC 12 warns (-Wrestrict, a false positive) on assigning
    // a short literal to a std::string here.
    rec.policy = std::string("optimum");
    rec.policy_version = std::string("1");
    rec.policy_config =
        join_options({{"incumbent", o.incumbent}, {"time_limit", fmt::format("{}", o.time_limit)}});
    rec.bounds = lower_bounds(def.info(), def.failure_plan());
    std::optional<RunWriter> writer;
    if (!vm.count("no-store")) {
        CampaignInfo info;
        info.name = fmt::format("optimum {} x{}", def.name, o.runs);
        info.command_line = command_line();
        if (vm.count("scenario")) info.source_text = read_file(vm["scenario"].as<std::string>());
        check_store_target(vm["db"].as<std::string>());
        writer.emplace(vm["db"].as<std::string>(), info);
    }

    std::vector<Row> rows;
    Summary summary;
    for (std::uint64_t run = o.first; run < o.first + o.runs; ++run) {
        RunResult replay;
        try {
            rows.push_back(solve_run(def, o, run, incumbent.get(), replay));
        } catch (const std::runtime_error& e) {
            if (writer) writer->flush();
            std::cerr << "seqalloc optimum: " << e.what() << "\n";
            return kExitFailure;
        }
        const OptimumResult& r = rows.back().r;
        summary.add(r);
        if (!o.quiet)
            std::cerr << fmt::format(
                "optimum: run {}: {:.0f} ({}), bound {:.0f}, {} nodes, {:.2f} s\n", run,
                r.completion,
                r.proven        ? "proven"
                : r.memory_stop ? "not proven: memory budget"
                                : "not proven: time limit",
                r.lower_bound, r.nodes, r.seconds);
        if (!writer) continue;
        rec.run_number = run;
        rec.result = replay;
        rec.wall_time_s = r.seconds;
        rec.instance_bound = r.instance_bound;
        rec.extra_bounds = {{"optimum", r.lower_bound}};
        rec.extra_scalars = {{"proven", r.proven ? 1.0 : 0.0},
                             {"search_nodes", static_cast<double>(r.nodes)},
                             {"search_seconds", r.seconds}};
        writer->add(rec);
        writer->flush();  // a search can take long: what it found is committed at once
    }
    if (writer) writer->flush();
    const RunWriter* w = writer ? &*writer : nullptr;
    if (o.json)
        print_json(summary_json(def, o, rows, summary, w));
    else
        print_text(def, o, rows, summary, w);
    return kExitOk;
}

}  // namespace seqalloc::cli
