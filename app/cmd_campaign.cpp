// seqalloc campaign — expand a campaign file into numbered runs, run the missing ones, store them.
#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <fmt/ranges.h>

#include <filesystem>

#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/campaign_exec.hpp"
#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "core/config/scenario_io.hpp"
#include "results/merge.hpp"

namespace seqalloc::cli {

#ifdef SEQALLOC_HAVE_MPI
int run_campaign_mpi(const std::string& file, const std::string& db, Shard shard, int threads,
                     bool json, bool quiet);
#endif

namespace {
// How many of the run indices [0, n) are in the shard.
std::size_t in_shard_below(std::size_t n, Shard s) {
    if (s.count <= 1) return n;
    const auto count = static_cast<std::size_t>(s.count), index = static_cast<std::size_t>(s.index);
    return n / count + (n % count > index ? 1 : 0);
}

// The campaign's stored runs in scope. A run's key is a SHA-256 made when asked for: each
// stored key is compared with the key of the run at its stored index (one SHA-256 per stored
// run, not per run); only a key found elsewhere (the file changed since) makes every run's.
std::size_t stored_in_scope(SQLite::Database& ro, const PreparedCampaign& prep) {
    const Campaign& c = prep.campaign;
    const auto keys = stored_run_keys(ro, c.name);
    if (keys.empty()) return 0;
    std::size_t matched = 0, in_scope = 0;
    try {
        SQLite::Statement q(ro,
                            "SELECT run_key, run_index FROM campaign_run WHERE campaign_name = ?");
        q.bind(1, c.name);
        while (q.executeStep()) {
            const long long i = q.getColumn(1).getInt64();
            if (i < 0 || static_cast<std::uint64_t>(i) >= c.runs.size()) break;
            const CampaignRun r = c.runs[static_cast<std::size_t>(i)];
            if (r.key != q.getColumn(0).getString()) break;
            ++matched;
            in_scope += in_shard(r.index, prep.shard) && prep.point_policy[r.point] >= 0;
        }
    } catch (const SQLite::Exception&) {  // an older schema without run_index: compare all
    }
    if (matched == keys.size()) return in_scope;
    std::size_t stored = 0;
    for (std::size_t i : prep.in_scope) stored += keys.count(c.runs[i].key);
    return stored;
}

// --dry-run: the expansion and what the database holds already, read only. The runs are
// counted per stretch of one point's runs, not one by one (10^7 runs, 10^4 experiments).
int print_dry_run(const PreparedCampaign& prep, const std::string& db, Shard shard, bool json) {
    const Campaign& c = prep.campaign;
    std::map<std::string, std::size_t> per_exp;
    c.runs.for_each_segment([&](std::size_t point, std::size_t start, std::size_t count) {
        const std::size_t n = in_shard_below(start + count, shard) - in_shard_below(start, shard);
        if (prep.point_policy[point] >= 0 && n > 0) per_exp[c.points[point].experiment] += n;
    });
    std::size_t stored = 0;
    // Read only: a dry run writes nothing, not even the schema (an empty file holds no runs).
    if (std::filesystem::exists(db) && std::filesystem::file_size(db) > 0) {
        try {
            check_result_db(db);
        } catch (const std::runtime_error& e) {
            throw InputError(fmt::format("--db {}", e.what()));
        }
        SQLite::Database ro(db, SQLite::OPEN_READONLY);
        if (has_campaign_links(ro)) {
            stored = stored_in_scope(ro, prep);
        }
    }
    if (json) {
        print_json(nlohmann::json{{"campaign", c.name},
                                  {"runs_total", prep.in_scope.size()},
                                  {"runs_stored", stored},
                                  {"points", c.points.size()},
                                  {"runs_unavailable", prep.runs_unavailable},
                                  {"experiments", per_exp}});
        return kExitOk;
    }
    std::cout << fmt::format(
        "campaign {}: {} points, {} runs in shard {}/{} ({} already stored in {}), {} skipped "
        "(optional policies whose plugin or model is missing), {} duplicates dropped\n",
        c.name, c.points.size(), prep.in_scope.size(), shard.index, shard.count, stored, db,
        prep.runs_unavailable, c.duplicates_dropped);
    for (const auto& [e, n] : per_exp) std::cout << fmt::format("  [{}] {} runs\n", e, n);
    return kExitOk;
}
}  // namespace

int cmd_campaign(const std::vector<std::string>& args) {
    po::options_description desc("campaign options");
    // clang-format off
    desc.add_options()
        ("db", po::value<std::string>()->default_value("results/seqalloc.db"),
         "SQLite results database")
        ("threads", po::value<std::string>(),
         "worker threads (default: all cores; results do not depend on it)")
        ("shard", po::value<std::string>()->default_value("0/1"),
         "run only part i of N (0-based): run k is in part k mod N")
        ("mpi",
         "run under mpirun: rank 0 writes the database, the other ranks take runs dynamically")
        ("dry-run",
         "print the expansion (points and run counts) and what is already stored; write nothing")
        ("json", "print one JSON object at the end instead of the text summary")
        ("quiet,q", "no progress");
    // clang-format on
    po::options_description hidden;
    hidden.add_options()("file", po::value<std::string>());
    po::positional_options_description pos;
    pos.add("file", 1);
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm,
            "seqalloc campaign FILE [--db F] [--threads N] [--shard i/N] [--mpi] [--json]",
            "Expands the campaign file (docs/campaigns.md) into numbered runs and runs those that "
            "the\n"
            "database does not hold yet: running it again resumes, a kill loses at most the runs "
            "of the\n"
            "last ~0.5 s, and no run is ever stored twice. Run r of a point gives the same result\n"
            "whatever --threads, --shard or --mpi. Merge shard databases with seqalloc merge.",
            &hidden, &pos))
        return kExitOk;
    if (!vm.count("file"))
        throw InputError("FILE: the campaign file is required (seqalloc campaign FILE)");
    const std::string file = vm["file"].as<std::string>();
    const Shard shard = parse_shard(vm["shard"].as<std::string>());
    const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const int threads =
        vm.count("threads")
            ? static_cast<int>(parse_integer("threads", vm["threads"].as<std::string>(), 1, 256))
            : hw;
    const bool json = vm.count("json") != 0;
    const bool quiet = json || vm.count("quiet") != 0;
    const std::string db = vm["db"].as<std::string>();

    if (vm.count("mpi")) {
#ifdef SEQALLOC_HAVE_MPI
        return run_campaign_mpi(file, db, shard, threads, json, quiet);
#else
        throw InputError(
            "--mpi: this seqalloc was built without MPI (install libopenmpi-dev and reconfigure)");
#endif
    }

    // A dry run starts no policy: it runs no policy code (a Python policy's module is not
    // imported), only checks the options against the declarations.
    PreparedCampaign prep = prepare_campaign(file, shard, !vm.count("dry-run"));
    check_store_target(db);  // read only: a dry run writes nothing either
    check_stream_layout(prep, db);
    note_missing_policies(prep);

    if (vm.count("dry-run")) return print_dry_run(prep, db, shard, json);

    auto store = open_store(db);
    CampaignWriter writer(prep, *store, command_line());
    const double t0 = now_seconds();
    Progress progress("campaign", writer.todo().size(), !quiet);
    run_local(prep, writer, threads, progress);
    writer.flush();
    progress.finish();
    print_campaign_summary(prep, writer, store->path(), now_seconds() - t0, threads, 1, json);
    return kExitOk;
}

}  // namespace seqalloc::cli
