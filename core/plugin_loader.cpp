#include "core/plugin_loader.hpp"

#include <dlfcn.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "core/sha256.hpp"

namespace fs = std::filesystem;

namespace seqalloc {

std::string executable_dir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string(".") : exe.parent_path().string();
}

std::vector<std::string> PolicyLibrary::plugin_dirs() {
    std::vector<std::string> dirs;
    if (const char* env = std::getenv("SEQALLOC_PLUGIN_PATH")) {
        std::string s(env);
        std::size_t start = 0;
        while (start <= s.size()) {
            const std::size_t colon = s.find(':', start);
            const std::string part = s.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
            if (!part.empty()) dirs.push_back(part);
            if (colon == std::string::npos) break;
            start = colon + 1;
        }
    }
    const std::string exe = executable_dir();
    dirs.push_back(exe + "/plugins");
    dirs.push_back(exe + "/../lib/seqalloc/plugins");
    return dirs;
}

static bool looks_like_path(const std::string& spec) {
    return spec.find('/') != std::string::npos || spec.ends_with(".so");
}

PolicyLibrary PolicyLibrary::open(const std::string& spec) {
    std::string path;
    if (looks_like_path(spec)) {
        if (!fs::exists(spec)) throw PluginError(fmt::format("policy plugin {}: no such file", spec));
        path = fs::absolute(spec).string();
    } else {
        for (const auto& dir : plugin_dirs()) {
            const fs::path p = fs::path(dir) / ("seqalloc_" + spec + ".so");
            if (fs::exists(p)) {
                path = fs::weakly_canonical(p).string();
                break;
            }
        }
        if (path.empty()) {
            std::string known;
            for (const auto& n : discover()) known += (known.empty() ? "" : ", ") + n;
            throw PluginError(fmt::format("policy '{}' not found: no seqalloc_{}.so in the plugin folders (known: {})",
                                          spec, spec, known.empty() ? "none" : known));
        }
    }
    PolicyLibrary lib;
    lib.path_ = path;
    lib.handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib.handle_) {
        const char* why = dlerror();
        throw PluginError(fmt::format("policy plugin {}: cannot load: {}", path, why ? why : "unknown error"));
    }
    auto entry = reinterpret_cast<seqalloc_policy_entry_fn>(dlsym(lib.handle_, SEQALLOC_POLICY_ENTRY));
    if (!entry)
        throw PluginError(fmt::format("policy plugin {}: no symbol {} (build it with SEQALLOC_POLICY_PLUGIN)", path,
                                      SEQALLOC_POLICY_ENTRY));
    const seqalloc_policy_plugin_v1* p = entry();
    if (!p) throw PluginError(fmt::format("policy plugin {}: {} returned null", path, SEQALLOC_POLICY_ENTRY));
    if (p->api_version != SEQALLOC_POLICY_API_VERSION)
        throw PluginError(fmt::format("policy plugin {}: built for plugin API version {}, this seqalloc has version {}; rebuild it",
                                      path, p->api_version, SEQALLOC_POLICY_API_VERSION));
    if (p->struct_size < sizeof(seqalloc_policy_plugin_v1) || !p->create || !p->destroy || !p->name || !p->version)
        throw PluginError(fmt::format("policy plugin {}: incomplete plugin descriptor", path));
    lib.plugin_ = p;
    lib.name_ = p->name;
    lib.version_ = p->version;
    lib.sha256_ = sha256_file_hex(path);
    return lib;
}

std::vector<std::string> PolicyLibrary::discover() {
    std::vector<std::string> names;
    std::set<std::string> seen;
    for (const auto& dir : plugin_dirs()) {
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) continue;
        std::vector<fs::path> files;
        for (const auto& e : fs::directory_iterator(dir, ec)) files.push_back(e.path());
        std::sort(files.begin(), files.end());
        for (const auto& f : files) {
            const std::string fn = f.filename().string();
            if (!fn.starts_with("seqalloc_") || !fn.ends_with(".so")) continue;
            const std::string n = fn.substr(9, fn.size() - 12);
            if (seen.insert(n).second) names.push_back(n);
        }
    }
    return names;
}

PolicyLibrary::PolicyLibrary(PolicyLibrary&& o) noexcept
    : handle_(o.handle_), plugin_(o.plugin_), name_(std::move(o.name_)), version_(std::move(o.version_)),
      path_(std::move(o.path_)), sha256_(std::move(o.sha256_)) {
    o.handle_ = nullptr;
    o.plugin_ = nullptr;
}

PolicyLibrary& PolicyLibrary::operator=(PolicyLibrary&& o) noexcept {
    if (this != &o) {
        if (handle_) dlclose(handle_);
        handle_ = o.handle_;
        plugin_ = o.plugin_;
        name_ = std::move(o.name_);
        version_ = std::move(o.version_);
        path_ = std::move(o.path_);
        sha256_ = std::move(o.sha256_);
        o.handle_ = nullptr;
        o.plugin_ = nullptr;
    }
    return *this;
}

PolicyLibrary::~PolicyLibrary() {
    // Plugins stay mapped until exit: a policy's static objects may outlive its handle here,
    // and unloading buys nothing in a batch process.
}

PolicyPtr PolicyLibrary::create(const PolicyConfig& config) const {
    char err[512] = {0};
    Policy* p = plugin_->create(&config, err, sizeof err);
    if (!p) throw PluginError(fmt::format("policy '{}': cannot create: {}", name_, err[0] ? err : "no reason given"));
    return PolicyPtr(p, PolicyDeleter{plugin_->destroy});
}

}  // namespace seqalloc
