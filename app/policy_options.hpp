// app/policy_options.hpp — --policy, --policy-opt, --model and --db, shared by every command.
#pragma once
#include <boost/program_options.hpp>
#include <cstdint>
#include <memory>

#include "core/runtime/batch_runner.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "results/run_batch.hpp"  // LoadedPolicy
#include "results/store_target.hpp"

namespace seqalloc {
class ResultStore;
namespace cli {

void add_policy_options(boost::program_options::options_description& desc);
// What run and train share after their own options: add_output_options, the policy options
// and the scenario flags (group `scenario_title`).
void add_common_options(boost::program_options::options_description& desc, const char* db_help,
                        const char* no_store_help, const char* scenario_title);
// --db (`db_help` says what it stores), --no-store, --json, --quiet (run, train, optimum).
void add_output_options(boost::program_options::options_description& desc, const char* db_help,
                        const char* no_store_help, const char* quiet_help = "no progress line");
// The scenario flags in a group of their own, titled `title`.
void add_scenario_group(boost::program_options::options_description& desc, const char* title);

// The runs a command plays (run, optimum): --runs (default `runs_default`) and --first-run.
void add_run_range_options(boost::program_options::options_description& desc,
                           const char* runs_default, const char* runs_help);
struct RunRange {
    std::size_t runs = 0;
    std::uint64_t first = 0;
};
// --runs in [1, max_runs], --first-run in [0, 2^62], first-run + runs - 1 at most 2^62;
// InputError naming the field otherwise.
RunRange parse_run_range(const boost::program_options::variables_map& vm, long long max_runs);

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
