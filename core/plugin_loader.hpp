// core/plugin_loader.hpp — finds and loads policy plugins (shared libraries).
//
//   PolicyLibrary lib = PolicyLibrary::open("greedy");      // by name, from the plugin folder
//   PolicyLibrary mine = PolicyLibrary::open("./libmine.so"); // by path
//   auto policy = lib.create(config);                       // one instance per worker thread
//
// Every failure (missing file, missing symbol, wrong API version, a create that fails)
// throws PluginError with one line that says what to do.
#pragma once
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "seqalloc/policy.hpp"

namespace seqalloc {

class PluginError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct PolicyDeleter {
    void (*destroy)(Policy*) = nullptr;
    void operator()(Policy* p) const noexcept {
        if (p && destroy) destroy(p);
    }
};
using PolicyPtr = std::unique_ptr<Policy, PolicyDeleter>;

class PolicyLibrary {
public:
    // `spec` is a name (looked up as seqalloc_<name>.so in plugin_dirs()) or a path to a .so.
    static PolicyLibrary open(const std::string& spec);
    // Plugin folders: $SEQALLOC_PLUGIN_PATH (colon separated), <exe dir>/plugins,
    // <exe dir>/../lib/seqalloc/plugins.
    static std::vector<std::string> plugin_dirs();
    // Every loadable plugin in plugin_dirs(), first found wins per name.
    static std::vector<std::string> discover();

    PolicyLibrary(PolicyLibrary&&) noexcept;
    PolicyLibrary& operator=(PolicyLibrary&&) noexcept;
    PolicyLibrary(const PolicyLibrary&) = delete;
    PolicyLibrary& operator=(const PolicyLibrary&) = delete;
    ~PolicyLibrary();

    PolicyPtr create(const PolicyConfig& config) const;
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

}  // namespace seqalloc
