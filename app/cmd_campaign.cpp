// seqalloc campaign — expand a campaign file into numbered runs, run the missing ones, store them.
#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <fmt/ranges.h>

#include <filesystem>

#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "app/campaign_exec.hpp"
#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "app/slurm_script.hpp"
#include "core/config/scenario_io.hpp"
#include "results/db_files.hpp"
#include "results/merge.hpp"

namespace seqalloc::cli {

namespace fs = std::filesystem;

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
        check_result_input(db);
        const auto opened = open_read_only(db);
        SQLite::Database& ro = *opened;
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

// Sends std::cout to std::cerr while it lives: a model trained for the campaign reports on
// stderr, so the campaign's own output (its --json object) stays alone on stdout.
struct CoutToCerr {
    std::streambuf* saved = std::cout.rdbuf(std::cerr.rdbuf());
    CoutToCerr() = default;
    CoutToCerr(const CoutToCerr&) = delete;
    CoutToCerr& operator=(const CoutToCerr&) = delete;
    ~CoutToCerr() { std::cout.rdbuf(saved); }
};

// With --train-missing every missing model needs a train entry: checked before anything is
// written.
void check_recipes(const std::vector<MissingModel>& missing, const std::string& file) {
    for (const MissingModel& m : missing)
        if (!m.recipe)
            throw InputError(fmt::format(
                "--train-missing: model {} (read by {}) has no train entry in {} (train = MODEL: "
                "seqalloc train arguments; docs/campaigns.md)",
                keys::escaped(m.model, 4096), fmt::join(m.policies, ", "),
                keys::escaped(file, 4096)));
}

// The models the campaign's policies read that do not exist: each said before the campaign
// starts, with the one command that makes it, or made now (`train`: --train-missing) the way
// `seqalloc train` makes it, stored in the campaign's database.
void bring_models(const std::vector<MissingModel>& missing, const std::string& file,
                  const std::string& db, bool train) {
    for (const MissingModel& m : missing) {
        const std::string policies = fmt::format("{}", fmt::join(m.policies, ", "));
        if (!m.recipe) {
            std::cerr << fmt::format(
                "seqalloc campaign: model {} (read by {}) does not exist, and {} has no train "
                "entry that makes it\n",
                keys::escaped(m.model, 4096), policies, keys::escaped(file, 4096));
            continue;
        }
        std::vector<std::string> args = m.recipe->args;
        args.insert(args.end(), {"--out", m.model, "--db", db});
        const std::string command = fmt::format("seqalloc train {}", fmt::join(args, " "));
        if (!train) {
            std::cerr << fmt::format(
                "seqalloc campaign: model {} (read by {}) does not exist: make it with `{}`, or "
                "run the campaign with --train-missing (its runs are skipped otherwise)\n",
                keys::escaped(m.model, 4096), policies, keys::escaped(command, 4096));
            continue;
        }
        std::cerr << fmt::format("seqalloc campaign: training the missing model {}: {}\n",
                                 keys::escaped(m.model, 4096), keys::escaped(command, 4096));
        const fs::path folder = fs::path(m.model).parent_path();
        std::error_code ec;
        if (!folder.empty()) fs::create_directories(folder, ec);
        if (ec)
            throw InputError(fmt::format("{}: cannot create the folder {}: {}", keys::escaped(file),
                                         keys::escaped(folder.string()), ec.message()));
        args.push_back("-q");
        CoutToCerr to_stderr;
        cmd_train(args);
    }
}

// --train-missing: everything but the missing models is checked before anything is trained
// (a point reading a missing model counts as optional for this check).
void check_before_training(const Campaign& c, const std::vector<MissingModel>& missing,
                           Shard shard) {
    Campaign probe = c;
    for (CampaignPoint& pt : probe.points)
        for (const auto& [k, v] : pt.policy_options_resolved)
            for (const MissingModel& m : missing)
                if (is_file_option(k) && v == m.model) pt.policy_optional = true;
    prepare_campaign(std::move(probe), shard);
}

// The campaign's own database when --db is not given: results/NAME/NAME.db.
std::string default_db(const Campaign& c) {
    return (fs::path("results") / c.name / (c.name + ".db")).string();
}
// The database (the campaign's own unless --db names one) and the models the campaign needs,
// said or trained; `prep` is the prepared campaign when it was made on the way.
std::string store_and_models(const po::variables_map& vm, const Campaign& campaign, Shard shard,
                             std::optional<PreparedCampaign>& prep) {
    const std::string& file = campaign.path;
    const bool dry = vm.count("dry-run") != 0;
    const bool own_db = !vm.count("db");
    const std::string db = own_db ? default_db(campaign) : vm["db"].as<std::string>();
    if (!own_db || fs::is_directory(fs::path(db).parent_path())) check_store_target(db);
    check_stream_layout(campaign, db);  // read only, before a model is trained into it
    const bool train = vm.count("train-missing") && !dry;
    const std::vector<MissingModel> missing = missing_models(campaign);
    if (train) {
        check_recipes(missing, file);
        check_before_training(campaign, missing, shard);
    }
    // Without training, everything is checked before the models are named: a refusal is one
    // line.
    if (!train && !vm.count("mpi")) prep.emplace(prepare_campaign(campaign, shard, !dry));
    if (own_db && !dry) {
        std::error_code ec;
        fs::create_directories(fs::path(db).parent_path(), ec);
        if (ec)
            throw InputError(fmt::format("--db {}: cannot create its folder: {}", keys::escaped(db),
                                         ec.message()));
    }
    bring_models(missing, file, db, train);
    return db;
}

po::options_description campaign_options() {
    po::options_description desc("campaign options");
    // clang-format off
    desc.add_options()
        ("db", po::value<std::string>(),
         "SQLite results database (default: results/NAME/NAME.db, NAME the campaign's name; "
         "that folder is made when missing)")
        ("train-missing",
         "train each model the campaign's policies read that does not exist yet, with the "
         "campaign file's train entry, before the runs (stored in the database as seqalloc "
         "train stores it)")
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
    return desc;
}
}  // namespace

int cmd_campaign(const std::vector<std::string>& args) {
    const po::options_description desc = campaign_options();
    po::options_description hidden;
    hidden.add_options()("file", po::value<std::string>());
    po::positional_options_description pos;
    pos.add("file", 1);
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm,
            "seqalloc campaign FILE [--db F] [--threads N] [--shard i/N] [--mpi] "
            "[--train-missing] [--json]\n"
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
    const bool dry = vm.count("dry-run") != 0;
    if (vm.count("mpi") && vm.count("train-missing"))
        throw InputError(
            "--train-missing: not with --mpi (every rank would train it); train first: run the "
            "campaign without --mpi and with --dry-run to see the command");
    // The campaign is read first: its name gives the default database, its policies' options
    // the models it needs.
    const Campaign campaign = load_campaign(file);
    if (slurm_requested(vm))
        return write_slurm_scripts(
            vm, file, vm.count("db") ? vm["db"].as<std::string>() : default_db(campaign), threads,
            !vm.count("db"));
    std::optional<PreparedCampaign> prep;
    const std::string db = store_and_models(vm, campaign, shard, prep);

    // A dry run reads only, under --mpi too: no MPI is started and nothing runs.
    if (vm.count("mpi") && !vm.count("dry-run")) {
#ifdef SEQALLOC_HAVE_MPI
        return run_campaign_mpi(file, db, shard, threads, json, quiet);
#else
        throw InputError(
            "--mpi: this seqalloc was built without MPI (install libopenmpi-dev and reconfigure)");
#endif
    }

    // A dry run starts no policy: it runs no policy code (a Python policy's module is not
    // imported), only checks the options against the declarations.
    if (!prep) prep.emplace(prepare_campaign(campaign, shard, !dry));
    note_missing_policies(*prep);

    if (dry) return print_dry_run(*prep, db, shard, json);

    auto store = open_store(db);
    CampaignWriter writer(*prep, *store, command_line());
    const double t0 = now_seconds();
    Progress progress("campaign", writer.todo().size(), !quiet);
    run_local(*prep, writer, threads, progress);
    writer.flush();
    progress.finish();
    print_campaign_summary(*prep, writer, store->path(), now_seconds() - t0, threads, 1, json);
    return kExitOk;
}

}  // namespace seqalloc::cli
