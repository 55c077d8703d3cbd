#include "app/policy_options.hpp"

#include <SQLiteCpp/SQLiteCpp.h>
#include <fmt/format.h>
#include <sqlite3.h>

#include <filesystem>

#include "app/cli.hpp"
#include "core/campaign/campaign.hpp"
#include "core/config/scenario.hpp"
#include "core/config/scenario_io.hpp"
#include "results/db_files.hpp"
#include "results/merge.hpp"
#include "results/result_store.hpp"

namespace seqalloc::cli {

namespace po = boost::program_options;

void add_policy_options(po::options_description& desc) {
    // clang-format off
    desc.add_options()
        ("policy", po::value<std::string>()->value_name("P"),
         "policy plugin: a name (seqalloc policies) or a path to a .so")
        ("policy-opt", po::value<std::vector<std::string>>()->value_name("K=V")->composing(),
         "an option for the policy, repeatable (e.g. --policy-opt model=m.bin); the keys "
         "and ranges the plugin declares are listed by seqalloc policies --policy P")
        ("model", po::value<std::string>()->value_name("FILE"),
         "shorthand for --policy-opt model=FILE")
        ("base", po::value<std::string>()->value_name("P"),
         "shorthand for --policy-opt base=P (the rollout's base policy)");
    // clang-format on
}

PolicyConfig parse_policy_opts(const std::vector<std::string>& opts, const char* flag) {
    PolicyConfig c;
    for (const auto& o : opts) {
        const auto eq = o.find('=');
        if (eq == std::string::npos || eq == 0)
            throw InputError(fmt::format("{} {}: must be KEY=VALUE", flag, keys::escaped(o)));
        const std::string key = o.substr(0, eq);
        if (const auto it = c.values.find(key); it != c.values.end())
            throw InputError(fmt::format("{} {}={} and {} {}: {} is given twice; give it once",
                                         flag, keys::escaped(key), keys::escaped(it->second), flag,
                                         keys::escaped(o), keys::escaped(key)));
        c.values[key] = o.substr(eq + 1);
    }
    return c;
}

void set_shorthand(PolicyConfig& c, const std::string& key, const char* flag,
                   const std::string& value, const char* opt_flag) {
    if (const auto it = c.values.find(key); it != c.values.end())
        throw InputError(fmt::format("{} {} and {} {}={}: both set {}; give one", flag,
                                     keys::escaped(value), opt_flag, keys::escaped(key),
                                     keys::escaped(it->second), keys::escaped(key)));
    c.values[key] = value;
}

void add_output_options(po::options_description& desc, const char* db_help,
                        const char* no_store_help, const char* quiet_help) {
    // clang-format off
    desc.add_options()
        ("db", po::value<std::string>()->default_value("results/seqalloc.db"), db_help)
        ("no-store", no_store_help)
        ("json", "print one JSON object instead of the text summary")
        ("quiet,q", quiet_help);
    // clang-format on
}

void add_scenario_group(po::options_description& desc, const char* title) {
    po::options_description scen(title);
    add_scenario_options(scen);
    desc.add(scen);
}

void add_common_options(po::options_description& desc, const char* db_help,
                        const char* no_store_help, const char* scenario_title) {
    add_output_options(desc, db_help, no_store_help);
    add_policy_options(desc);
    add_scenario_group(desc, scenario_title);
}

void add_run_range_options(po::options_description& desc, const char* runs_default,
                           const char* runs_help) {
    // clang-format off
    desc.add_options()
        ("runs", po::value<std::string>()->default_value(runs_default), runs_help)
        ("first-run", po::value<std::string>()->default_value("0"),
         "number of the first run (runs are first-run, first-run+1, ...)");
    // clang-format on
}

RunRange parse_run_range(const po::variables_map& vm, long long max_runs) {
    RunRange r;
    r.runs =
        static_cast<std::size_t>(parse_integer("runs", vm["runs"].as<std::string>(), 1, max_runs));
    r.first = static_cast<std::uint64_t>(
        parse_integer("first-run", vm["first-run"].as<std::string>(), 0, (1LL << 62)));
    if (r.first + r.runs - 1 > (std::uint64_t{1} << 62))
        throw InputError(fmt::format("runs: first-run + runs - 1 = {}: must be at most {}",
                                     r.first + r.runs - 1, std::uint64_t{1} << 62));
    return r;
}

LoadedPolicy load_policy(const po::variables_map& vm, const ScenarioDef& def, const char* key) {
    if (!vm.count(key))
        throw InputError(fmt::format("--{} is required (see seqalloc policies)", key));
    LoadedPolicy out;
    out.library = std::make_unique<PolicyLibrary>(PolicyLibrary::open(vm[key].as<std::string>()));
    std::vector<std::string> opts;
    if (vm.count("policy-opt")) opts = vm["policy-opt"].as<std::vector<std::string>>();
    out.spec.config = parse_policy_opts(opts);
    for (const char* flag : {"model", "base"})
        if (vm.count(flag))
            set_shorthand(out.spec.config, flag, fmt::format("--{}", flag).c_str(),
                          vm[flag].as<std::string>());
    out.spec.config_text = join_options(out.spec.config.values);
    out.spec.library = out.library.get();
    probe_policy(out.spec, def);  // fail now (options, model, a base's model), not in a worker
    return out;
}

void check_store_target(const std::string& path, const char* field) {
    check_db_name(path, field);
    const std::string shown = keys::escaped(path);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        require_folder_of(path, field);
        return;
    }
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(fmt::format("{} {}: not a regular file", field, shown));
    if (std::filesystem::file_size(path, ec) == 0) return;  // an empty file is an empty database
    try {
        {
            // A database with no tables yet (another process may be creating it) is empty too.
            const auto db = open_read_only(path);
            if (db->execAndGet("SELECT count(*) FROM sqlite_master").getInt() == 0) return;
        }
        check_result_db(path);
    } catch (const SQLite::Exception& e) {
        // Not a database: bad input. Damaged, unreadable, locked past the busy timeout: a
        // database error (exit 3).
        if ((e.getErrorCode() & 0xff) == SQLITE_NOTADB)
            throw InputError(fmt::format("{} {}: {}", field, shown, e.what()));
        const std::string what = e.what();
        if (what.rfind(path + ":", 0) == 0) throw;
        throw SQLite::Exception(fmt::format("{}: {}", path, what), e.getErrorCode());
    } catch (const std::runtime_error& e) {
        // check_result_db names the file itself; SQLite's own errors do not.
        const std::string what = e.what();
        if (what.rfind(path + ":", 0) == 0)
            throw InputError(fmt::format("{} {}", field, keys::escaped(what, 4096)));
        throw InputError(fmt::format("{} {}: {}", field, shown, what));
    }
}

std::unique_ptr<ResultStore> open_store(const std::string& path, const char* field) {
    // The folder is not created: a mistyped folder would hide the results in a new tree.
    check_db_name(path, field);
    require_folder_of(path, field);
    try {
        return std::make_unique<ResultStore>(path);
    } catch (const SQLite::Exception&) {
        // Read-only, damaged, locked past the busy timeout: a database error (exit 3).
        throw;
    } catch (const std::exception& e) {
        throw InputError(
            fmt::format("{} {}: cannot open: {}", field, keys::escaped(path), e.what()));
    }
}

}  // namespace seqalloc::cli
