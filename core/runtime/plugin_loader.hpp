// core/runtime/plugin_loader.hpp — finds and loads policy plugins (shared libraries).
//
//   PolicyLibrary lib = PolicyLibrary::open("greedy");      // by name, from the plugin folder
//   PolicyLibrary mine = PolicyLibrary::open("./libmine.so"); // by path
//   auto policy = lib.create(config);                       // one instance per worker thread
//
// A plugin found by name in a $SEQALLOC_PLUGIN_PATH folder (not the build's or the install's
// plugin folder) is named on stderr once per process: it may shadow a built-in policy.
// Every failure (missing file, missing symbol, wrong API version, a create that fails)
// throws PluginError with one line that says what to do. Options are checked against the
// plugin's declared Options (seqalloc/policy.hpp) before the policy is created: an unknown
// key or a value out of its range throws InputError naming the policy, the key and the range.
#pragma once
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "seqalloc/policy.hpp"

namespace seqalloc {

class PluginError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class PolicyLibrary {
public:
    // `spec` is a name (looked up as seqalloc_<name>.so in plugin_dirs()) or a path to a .so.
    static PolicyLibrary open(const std::string& spec);
    // Plugin folders: $SEQALLOC_PLUGIN_PATH (colon separated, absolute folders only: a
    // relative entry throws InputError), <exe dir>/plugins, <exe dir>/../lib/seqalloc/plugins.
    static std::vector<std::string> plugin_dirs();
    // The folder that stands for <exe dir> above: a host that is not the seqalloc executable
    // (the Python module) says where the seqalloc executable is or would be.
    static void set_home(const std::string& dir);
    // Every loadable plugin in plugin_dirs(), first found wins per name.
    static std::vector<std::string> discover();
    // open(spec), loaded once per process and kept (the host's create_policy, forwarded options).
    static const PolicyLibrary& cached(const std::string& spec);

    PolicyLibrary(PolicyLibrary&&) noexcept;
    PolicyLibrary& operator=(PolicyLibrary&&) noexcept;
    PolicyLibrary(const PolicyLibrary&) = delete;
    PolicyLibrary& operator=(const PolicyLibrary&) = delete;
    ~PolicyLibrary();

    // Creates a policy from options checked by checked(config, kOptionRun).
    PolicyPtr create(const PolicyConfig& config) const;
    // `config` checked against the declared options used by `use` (kOptionRun: the policy,
    // kOptionTrain: its trainer), with the declared defaults filled in. Throws InputError.
    PolicyConfig checked(const PolicyConfig& config, std::uint32_t use) const;
    // The options of `config` (defaults filled in) that name files the policy reads: options
    // declared as paths, its own and those of the policies it passes options on to, as
    // (key as given, file). Throws InputError as checked() does.
    std::vector<std::pair<std::string, std::string>> file_options(const PolicyConfig& config) const;
    // The declared options; declares_options() is false for a plugin built before plugins
    // declared them (its options are passed on unchecked, with a warning).
    std::span<const Option> options() const noexcept;
    bool declares_options() const noexcept;
    // Built with a Policy that has rank_batch (SEQALLOC_POLICY_FEATURE_RANK_BATCH); create()
    // wraps the policies of older plugins so that rank_batch is safe to call on any policy.
    bool has_rank_batch() const noexcept;
    // Bit `bit` of the plugin's SEQALLOC_POLICY_FEATURES (false for a plugin built before them).
    bool has_feature(std::uint64_t bit) const noexcept;
    const std::string& name() const noexcept { return name_; }
    const std::string& version() const noexcept { return version_; }
    const std::string& path() const noexcept { return path_; }
    const std::string& sha256() const noexcept { return sha256_; }
    const seqalloc_policy_plugin_v1& plugin() const noexcept { return *plugin_; }

private:
    PolicyLibrary() = default;
    void* handle_ = nullptr;
    const seqalloc_policy_plugin_v1* plugin_ = nullptr;
    std::string name_, version_, path_, sha256_;
};

std::string executable_dir();

// For listings and messages: "int", "real", ...; and what a value must be ("a number in [0, 1]"),
// worded as the key tables word a scenario key's range.
std::string option_type_name(OptionType t);
std::string option_range(const Option& o);
// Empty when `value` is a valid value of `o`, else what it must be ("must be an integer in
// [1, 64]"): integers and reals in the key tables' one number syntax (core/base/key_table.hpp).
std::string option_value_problem(const Option& o, const std::string& value);

}  // namespace seqalloc
