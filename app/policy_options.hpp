// app/policy_options.hpp — --policy, --policy-opt, --model and --db, shared by every command.
#pragma once
#include <boost/program_options.hpp>
#include <memory>

#include "core/runtime/batch_runner.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "results/run_batch.hpp"  // LoadedPolicy
#include "results/store_target.hpp"

namespace seqalloc {
class ResultStore;
namespace cli {

void add_policy_options(boost::program_options::options_description& desc);
// What run and train share after their own options: --db (`db_help` says what it stores),
// --no-store, --json, --quiet, the policy options and the scenario flags (group `scenario_title`).
void add_common_options(boost::program_options::options_description& desc, const char* db_help,
                        const char* no_store_help, const char* scenario_title);

// Loads the plugin and creates one instance, started on `def` (probe_policy), to check the
// options and models now, before any database is touched. Throws PluginError / InputError.
LoadedPolicy load_policy(const boost::program_options::variables_map& vm, const ScenarioDef& def,
                         const char* key = "policy");
// The K=V options of `flag`; a key given twice is refused (one value would silently win).
PolicyConfig parse_policy_opts(const std::vector<std::string>& opts,
                               const char* flag = "--policy-opt");
// Sets `key` from its shorthand flag (--model FILE: model=FILE); refused when the options of
// `opt_flag` set it already.
void set_shorthand(PolicyConfig& c, const std::string& key, const char* flag,
                   const std::string& value, const char* opt_flag = "--policy-opt");

}  // namespace cli
}  // namespace seqalloc
