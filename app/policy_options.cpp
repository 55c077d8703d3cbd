#include "app/policy_options.hpp"

#include <fmt/format.h>

#include "app/cli.hpp"
#include "core/config/scenario.hpp"
#include "core/config/scenario_io.hpp"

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
    const BatchRange r = parse_batch_range(vm["runs"].as<std::string>(),
                                           vm["first-run"].as<std::string>(), "1", max_runs);
    return {r.runs, r.first};
}

LoadedPolicy load_policy(const po::variables_map& vm, const ScenarioDef& def, const char* key) {
    if (!vm.count(key))
        throw InputError(fmt::format("--{} is required (see seqalloc policies)", key));
    auto library = std::make_unique<PolicyLibrary>(PolicyLibrary::open(vm[key].as<std::string>()));
    std::vector<std::string> opts;
    if (vm.count("policy-opt")) opts = vm["policy-opt"].as<std::vector<std::string>>();
    PolicyConfig config = parse_policy_opts(opts);
    for (const char* flag : {"model", "base"})
        if (vm.count(flag))
            set_shorthand(config, flag, fmt::format("--{}", flag).c_str(),
                          vm[flag].as<std::string>());
    return seqalloc::load_policy(std::move(library), std::move(config), def);
}

}  // namespace seqalloc::cli
