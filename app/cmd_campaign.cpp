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
#include "app/slurm_script.hpp"
#include "core/config/scenario_io.hpp"
#include "results/merge.hpp"

namespace seqalloc::cli {

#ifdef SEQALLOC_HAVE_MPI
int run_campaign_mpi(const std::string& file, const std::string& db, Shard shard, int threads,
                     bool json, bool quiet);
#endif

namespace {
// --dry-run: the expansion and what the database holds already, read only.
int print_dry_run(const PreparedCampaign& prep, const std::string& db, Shard shard, bool json) {
    const Campaign& c = prep.campaign;
    std::map<std::string, std::size_t> per_exp;
    for (std::size_t i : prep.in_scope) ++per_exp[c.points[c.runs.locate(i).point].experiment];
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
            const auto keys = stored_run_keys(ro, c.name);
            for (std::size_t i : prep.in_scope) stored += keys.count(c.runs[i].key);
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
    add_slurm_options(desc);
    po::options_description hidden;
    hidden.add_options()("file", po::value<std::string>());
    po::positional_options_description pos;
    pos.add("file", 1);
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm,
            "seqalloc campaign FILE [--db F] [--threads N] [--shard i/N] [--mpi] [--json]\n"
            "       seqalloc campaign FILE [--db F] --slurm-array N [--partition P] [--cpus C] "
            "[--time T]",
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
    if (slurm_requested(vm)) return write_slurm_scripts(vm, file, db, threads);

    // A dry run reads only, under --mpi too: no MPI is started and nothing runs.
    if (vm.count("mpi") && !vm.count("dry-run")) {
#ifdef SEQALLOC_HAVE_MPI
        return run_campaign_mpi(file, db, shard, threads, json, quiet);
#else
        throw InputError(
            "--mpi: this seqalloc was built without MPI (install libopenmpi-dev and reconfigure)");
#endif
    }

    PreparedCampaign prep = prepare_campaign(file, shard);
    check_store_target(db);  // read only: a dry run writes nothing either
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
