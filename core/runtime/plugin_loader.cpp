#include "core/runtime/plugin_loader.hpp"

#include <dlfcn.h>
#include <elf.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <map>
#include <mutex>
#include <set>

#include "core/base/key_table.hpp"
#include "core/config/sha256.hpp"
#include "seqalloc/input_file.hpp"

namespace fs = std::filesystem;

namespace seqalloc {

std::string executable_dir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string(".") : exe.parent_path().string();
}

namespace {

// The folders of $SEQALLOC_PLUGIN_PATH, in order. A relative entry would make the policy that
// runs depend on the working directory, so it is refused.
std::vector<std::string> env_plugin_dirs() {
    std::vector<std::string> dirs;
    const char* env = std::getenv("SEQALLOC_PLUGIN_PATH");
    if (!env) return dirs;
    const std::string s(env);
    std::size_t start = 0;
    while (start <= s.size()) {
        const std::size_t colon = s.find(':', start);
        const std::string part =
            s.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
        if (!part.empty() && !fs::path(part).is_absolute())
            throw InputError(fmt::format(
                "SEQALLOC_PLUGIN_PATH = {}: entry '{}' is relative; give absolute folders", s,
                part));
        if (!part.empty()) dirs.push_back(part);
        if (colon == std::string::npos) break;
        start = colon + 1;
    }
    return dirs;
}

std::string& plugin_home() {
    static std::string home;  // "" = the executable's folder
    return home;
}

std::vector<std::string> builtin_plugin_dirs() {
    const std::string exe = plugin_home().empty() ? executable_dir() : plugin_home();
    return {exe + "/plugins", exe + "/../lib/seqalloc/plugins"};
}

bool in_builtin_dir(const fs::path& file) {
    std::error_code ec;
    const fs::path dir = fs::weakly_canonical(file, ec).parent_path();
    for (const auto& b : builtin_plugin_dirs())
        if (fs::weakly_canonical(b, ec) == dir) return true;
    return false;
}

// A plugin found by name outside the build's and the install's plugin folders may shadow a
// built-in policy of the same name: say which file runs, once per file and process.
void note_foreign_plugin(const std::string& name, const std::string& path) {
    static std::mutex mu;
    static std::set<std::string> noted;
    std::lock_guard lock(mu);
    if (noted.insert(path).second)
        std::cerr << fmt::format("note: policy {} from {} (SEQALLOC_PLUGIN_PATH)\n", name, path);
}

// A shared object dlopen can map without faulting: a regular file (a FIFO would block) whose
// ELF header is this machine's (class, byte order, machine, a shared object), and whose
// program and section headers, and every segment and section they describe, lie within the
// file. A truncated file passes dlopen's own checks and then faults (SIGBUS) when a mapped
// page past its end is touched. "" when it is, else why not.
#if defined(__x86_64__)
constexpr Elf64_Half kElfMachine = EM_X86_64;
#elif defined(__aarch64__)
constexpr Elf64_Half kElfMachine = EM_AARCH64;
#else
constexpr Elf64_Half kElfMachine = EM_NONE;  // not checked
#endif

bool within(std::uint64_t offset, std::uint64_t bytes, std::uint64_t size) {
    return offset <= size && bytes <= size - offset;
}

template <class T>
bool read_at(int fd, std::uint64_t offset, T& out) {
    return ::pread(fd, &out, sizeof out, static_cast<off_t>(offset)) ==
           static_cast<ssize_t>(sizeof out);
}

std::string elf_problem(const InputFile& f) {
    const std::uint64_t size = f.size();
    Elf64_Ehdr h{};
    if (!read_at(f.fd(), 0, h) || std::memcmp(h.e_ident, ELFMAG, SELFMAG) != 0)
        return "not a shared library (no ELF header)";
    if (h.e_ident[EI_CLASS] != ELFCLASS64 || h.e_ident[EI_DATA] != ELFDATA2LSB ||
        (kElfMachine != EM_NONE && h.e_machine != kElfMachine))
        return "a shared library for another machine";
    if (h.e_type != ET_DYN)
        return "not a shared library (ELF type " + std::to_string(h.e_type) + ")";
    if (h.e_phentsize != sizeof(Elf64_Phdr) ||
        !within(h.e_phoff, std::uint64_t{h.e_phnum} * sizeof(Elf64_Phdr), size))
        return "truncated or corrupt (its program headers lie past its end)";
    for (unsigned i = 0; i < h.e_phnum; ++i) {
        Elf64_Phdr ph{};
        if (!read_at(f.fd(), h.e_phoff + i * sizeof ph, ph) ||
            (ph.p_type == PT_LOAD && !within(ph.p_offset, ph.p_filesz, size)))
            // Not which one: the message is the same for every build of the plugin (docs).
            return fmt::format(
                "truncated or corrupt (a loadable segment lies past its end, {} "
                "bytes)",
                size);
    }
    if (h.e_shnum == 0) return {};
    if (h.e_shentsize != sizeof(Elf64_Shdr) ||
        !within(h.e_shoff, std::uint64_t{h.e_shnum} * sizeof(Elf64_Shdr), size))
        return fmt::format("truncated or corrupt (its section headers lie past its end, {} bytes)",
                           size);
    for (unsigned i = 0; i < h.e_shnum; ++i) {
        Elf64_Shdr sh{};
        if (!read_at(f.fd(), h.e_shoff + i * sizeof sh, sh) ||
            (sh.sh_type != SHT_NOBITS && !within(sh.sh_offset, sh.sh_size, size)))
            return fmt::format("truncated or corrupt (a section lies past its end, {} bytes)",
                               size);
    }
    return {};
}

}  // namespace

void PolicyLibrary::set_home(const std::string& dir) {
    plugin_home() = dir;
}

std::vector<std::string> PolicyLibrary::plugin_dirs() {
    std::vector<std::string> dirs = env_plugin_dirs();
    for (auto& d : builtin_plugin_dirs()) dirs.push_back(std::move(d));
    return dirs;
}

static bool looks_like_path(const std::string& spec) {
    return spec.find('/') != std::string::npos || spec.ends_with(".so");
}

PolicyLibrary PolicyLibrary::open(const std::string& spec) {
    std::string path;
    if (looks_like_path(spec)) {
        if (!fs::exists(spec))
            throw PluginError(fmt::format("policy plugin {}: no such file", spec));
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
            throw PluginError(fmt::format(
                "policy '{}' not found: no seqalloc_{}.so in the plugin folders (known: {})", spec,
                spec, known.empty() ? "none" : known));
        }
    }
    // Checked before dlopen, which would block on a FIFO and map a truncated file.
    {
        const InputFile f = InputFile::open(path);
        const std::string why = f.ok() ? elf_problem(f) : f.problem();
        if (!why.empty()) throw PluginError(fmt::format("policy plugin {}: {}", path, why));
    }
    PolicyLibrary lib;
    lib.path_ = path;
    lib.handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib.handle_) {
        const char* why = dlerror();
        throw PluginError(
            fmt::format("policy plugin {}: cannot load: {}", path, why ? why : "unknown error"));
    }
    auto entry =
        reinterpret_cast<seqalloc_policy_entry_fn>(dlsym(lib.handle_, SEQALLOC_POLICY_ENTRY));
    if (!entry)
        throw PluginError(
            fmt::format("policy plugin {}: no symbol {} (build it with SEQALLOC_POLICY_PLUGIN)",
                        path, SEQALLOC_POLICY_ENTRY));
    const seqalloc_policy_plugin_v1* p = entry();
    if (!p)
        throw PluginError(
            fmt::format("policy plugin {}: {} returned null", path, SEQALLOC_POLICY_ENTRY));
    if (p->api_version != SEQALLOC_POLICY_API_VERSION)
        throw PluginError(
            fmt::format("policy plugin {}: built for plugin API version {}, this seqalloc has "
                        "version {}; rebuild it",
                        path, p->api_version, SEQALLOC_POLICY_API_VERSION));
    // Plugins built before the option table (struct_size ends at `options`) still load.
    if (p->struct_size < offsetof(seqalloc_policy_plugin_v1, options) || !p->create ||
        !p->destroy || !p->name || !p->version)
        throw PluginError(fmt::format("policy plugin {}: incomplete plugin descriptor", path));
    lib.plugin_ = p;
    lib.name_ = p->name;
    lib.version_ = p->version;
    lib.sha256_ = sha256_file_hex(path);
    if (!looks_like_path(spec) && !in_builtin_dir(path)) note_foreign_plugin(lib.name_, path);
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
    : handle_(o.handle_),
      plugin_(o.plugin_),
      name_(std::move(o.name_)),
      version_(std::move(o.version_)),
      path_(std::move(o.path_)),
      sha256_(std::move(o.sha256_)) {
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

const PolicyLibrary& PolicyLibrary::cached(const std::string& spec) {
    static std::mutex mu;
    static std::map<std::string, std::unique_ptr<PolicyLibrary>> libs;
    std::lock_guard lock(mu);
    auto& slot = libs[spec];
    if (!slot) slot = std::make_unique<PolicyLibrary>(PolicyLibrary::open(spec));
    return *slot;
}

bool PolicyLibrary::declares_options() const noexcept {
    return plugin_->struct_size >=
           offsetof(seqalloc_policy_plugin_v1, option_count) + sizeof(std::uint32_t);
}

bool PolicyLibrary::has_feature(std::uint64_t bit) const noexcept {
    return plugin_->struct_size >=
               offsetof(seqalloc_policy_plugin_v1, features) + sizeof(std::uint64_t) &&
           (plugin_->features & bit) != 0;
}

bool PolicyLibrary::has_rank_batch() const noexcept {
    return has_feature(SEQALLOC_POLICY_FEATURE_RANK_BATCH);
}

namespace {

// A policy of a plugin built before Policy::rank_batch: its vtable ends at rank(), so the host
// never lets a caller reach past it: this wrapper (built with today's Policy) forwards
// begin_run and rank, and its rank_batch is the default (false: rank one by one).
class Legacy final : public Policy {
public:
    explicit Legacy(PolicyPtr inner) : inner_(std::move(inner)) {}
    void begin_run(const RunContext& ctx) override { inner_->begin_run(ctx); }
    void rank(const Observation& obs, ActionList& out) override { inner_->rank(obs, out); }

private:
    PolicyPtr inner_;
};

void destroy_legacy(Policy* p) {
    delete static_cast<Legacy*>(p);
}

// A policy of a plugin built with rank_batch but before Policy::value: its vtable ends at
// rank_batch, so this wrapper forwards the three and its value() is the default (false).
class NoValue final : public Policy {
public:
    explicit NoValue(PolicyPtr inner) : inner_(std::move(inner)) {}
    void begin_run(const RunContext& ctx) override { inner_->begin_run(ctx); }
    void rank(const Observation& obs, ActionList& out) override { inner_->rank(obs, out); }
    bool rank_batch(std::span<const Observation* const> obs, std::span<ActionList> out) override {
        return inner_->rank_batch(obs, out);
    }

private:
    PolicyPtr inner_;
};

void destroy_no_value(Policy* p) {
    delete static_cast<NoValue*>(p);
}

}  // namespace

std::span<const Option> PolicyLibrary::options() const noexcept {
    if (!declares_options() || !plugin_->options) return {};
    return {plugin_->options, plugin_->option_count};
}

PolicyPtr PolicyLibrary::create(const PolicyConfig& config) const {
    const PolicyConfig checked_config = checked(config, kOptionRun);
    char err[512] = {0};
    Policy* p = plugin_->create(&checked_config, err, sizeof err);
    if (!p)
        throw PluginError(
            fmt::format("policy '{}': cannot create: {}", name_, err[0] ? err : "no reason given"));
    PolicyPtr policy(p, PolicyDeleter{plugin_->destroy});
    if (has_feature(SEQALLOC_POLICY_FEATURE_VALUE)) return policy;
    if (has_rank_batch())
        return PolicyPtr(new NoValue(std::move(policy)), PolicyDeleter{&destroy_no_value});
    return PolicyPtr(new Legacy(std::move(policy)), PolicyDeleter{&destroy_legacy});
}

}  // namespace seqalloc

// ---------------------------------------------------------------- declared options

namespace seqalloc {

namespace {

std::vector<std::string> split_choices(const char* choices) {
    std::vector<std::string> out;
    const std::string s = choices ? choices : "";
    std::size_t at = 0;
    while (at <= s.size()) {
        const auto bar = s.find('|', at);
        out.push_back(s.substr(at, bar == std::string::npos ? std::string::npos : bar - at));
        if (bar == std::string::npos) break;
        at = bar + 1;
    }
    return out;
}

// Compared as long double: exact for every long long an integer option may take.
bool in_range(const Option& o, long double v) {
    const bool lo_ok = (o.flags & kOptionLowOpen) ? v > o.lo : v >= o.lo;
    const bool hi_ok = (o.flags & kOptionHighOpen) ? v < o.hi : v <= o.hi;
    return lo_ok && hi_ok;
}

}  // namespace

// Numbers are read by the key tables' parsers (core/base/key_table.hpp), so an option takes
// exactly the numbers a scenario key takes ("+3", not "2.0" for an integer, no hex or inf).
std::string option_value_problem(const Option& o, const std::string& value) {
    switch (o.type) {
        case OptionType::integer: {
            long long v = 0;
            if (keys::parse_integer_text(value, v) == keys::Parsed::ok && in_range(o, v)) return {};
            return "must be " + option_range(o);
        }
        case OptionType::real: {
            double v = 0;
            if (keys::parse_real_text(value, v) == keys::Parsed::ok && in_range(o, v)) return {};
            return "must be " + option_range(o);
        }
        case OptionType::boolean:
            if (value == "0" || value == "1" || value == "true" || value == "false") return {};
            return "must be " + option_range(o);
        case OptionType::choice:
            for (const auto& c : split_choices(o.choices))
                if (value == c) return {};
            return "must be " + option_range(o);
        case OptionType::path: {  // a file the policy reads: a FIFO would block it forever
            if (value.empty()) return "must be a file name";
            // A missing file is the policy's to report (a trainer names files it writes later).
            const InputFile f = InputFile::open(value);
            if (!f.ok() && !f.missing()) return "cannot open: " + f.problem();
            return {};
        }
        case OptionType::text:
        case OptionType::forward:
            return {};
    }
    return {};
}

namespace {

const Option* find_option(std::span<const Option> decl, const std::string& key, std::uint32_t use) {
    for (const Option& o : decl)
        if (o.type != OptionType::forward && (o.flags & use) && key == o.name) return &o;
    return nullptr;
}

// The forward declaration that takes `key` ("P.*" by prefix first, then "*"), and the key
// as the target policy sees it.
const Option* find_forward(std::span<const Option> decl, const std::string& key, std::uint32_t use,
                           std::string& inner) {
    const Option* any = nullptr;
    for (const Option& o : decl) {
        if (o.type != OptionType::forward || !(o.flags & use)) continue;
        const std::string name = o.name;
        if (name == "*") {
            any = &o;
        } else if (name.size() > 2 && name.ends_with(".*") && key.size() > name.size() - 1 &&
                   key.compare(0, name.size() - 1, name, 0, name.size() - 1) == 0) {
            inner = key.substr(name.size() - 1);
            return &o;
        }
    }
    if (any) inner = key;
    return any;
}

std::string known_keys(std::span<const Option> decl, std::uint32_t use) {
    std::string known;
    for (const Option& o : decl)
        if (o.flags & use) known += (known.empty() ? "" : ", ") + std::string(o.name);
    return known.empty() ? "it declares none" : "known: " + known;
}

void warn_unchecked(const PolicyLibrary& lib) {
    static std::mutex mu;
    static std::set<std::string> warned;
    std::lock_guard lock(mu);
    if (warned.insert(lib.path()).second)
        std::cerr << fmt::format(
            "warning: policy plugin {} declares no options (built for an older plugin API): "
            "its options are passed on unchecked\n",
            lib.path());
}

}  // namespace

std::string option_type_name(OptionType t) {
    // Indexed by the value (OptionType counts 0, 1, 2, ...: part of the ABI, never reordered).
    constexpr const char* kNames[] = {"int", "real", "bool", "text", "path", "choice", "forward"};
    const auto i = static_cast<std::size_t>(t);
    return i < std::size(kNames) ? kNames[i] : "?";
}

std::string option_range(const Option& o) {
    // The key tables' wording and number form (keys::requirement, keys::num).
    auto bound = [&o](double v) {
        return o.type == OptionType::integer && std::abs(v) < 1e15
                   ? fmt::format("{}", static_cast<long long>(v))
                   : keys::num(v);
    };
    const char* open = (o.flags & kOptionLowOpen) ? "(" : "[";
    const char* close = (o.flags & kOptionHighOpen) ? ")" : "]";
    switch (o.type) {
        case OptionType::integer:
            return fmt::format("an integer in {}{}, {}{}", open, bound(o.lo), bound(o.hi), close);
        case OptionType::real:
            return fmt::format("a number in {}{}, {}{}", open, bound(o.lo), bound(o.hi), close);
        case OptionType::boolean:
            return "0, 1, true or false";
        case OptionType::choice: {
            std::string s;
            for (const auto& c : split_choices(o.choices)) s += (s.empty() ? "" : ", ") + c;
            return "one of " + s;
        }
        case OptionType::path:
            return "a file name";
        case OptionType::text:
            return "any text";
        case OptionType::forward:
            return fmt::format("passed on to the policy named by option {}",
                               o.choices ? o.choices : "?");
    }
    return {};
}

PolicyConfig PolicyLibrary::checked(const PolicyConfig& config, std::uint32_t use) const {
    if (!declares_options()) {
        if (!config.values.empty()) warn_unchecked(*this);
        return config;
    }
    const std::span<const Option> decl = options();
    PolicyConfig out;
    std::map<const Option*, PolicyConfig> forwarded;
    for (const auto& [key, value] : config.values) {
        if (const Option* o = find_option(decl, key, use)) {
            const std::string why = option_value_problem(*o, value);
            if (!why.empty())
                throw InputError(
                    fmt::format("policy option {}.{} = {}: {}", name_, key, value, why));
            out.values[key] = value;
            continue;
        }
        std::string inner;
        const Option* f = find_forward(decl, key, use, inner);
        if (!f)
            throw InputError(fmt::format(
                "policy option {}.{}: unknown option ({}; see seqalloc policies --policy {})",
                name_, key, known_keys(decl, use), name_));
        forwarded[f].values[inner] = value;
        out.values[key] = value;
    }
    fill_defaults(decl, out, use);
    // Forwarded keys are checked against the declaration of the policy they go to.
    for (const auto& [f, sub] : forwarded) {
        const std::string target = out.get(f->choices ? f->choices : "");
        if (target.empty()) continue;
        try {
            (void)cached(target).checked(sub, kOptionRun);
        } catch (const InputError& e) {
            throw InputError(
                fmt::format("{} (passed on by {} to its {})", e.what(), name_, f->choices));
        }
    }
    return out;
}

std::vector<std::pair<std::string, std::string>> PolicyLibrary::file_options(
    const PolicyConfig& config) const {
    std::vector<std::pair<std::string, std::string>> out;
    if (!declares_options()) return out;
    const std::span<const Option> decl = options();
    const PolicyConfig full = checked(config, kOptionRun);
    // Per target policy: what it is passed ("*" first, so "P.K" wins as the policies apply
    // them) and each passed key as given here.
    std::map<std::string, PolicyConfig> passed;
    std::map<std::string, std::map<std::string, std::string>> given;
    for (const bool any : {true, false})
        for (const auto& [key, value] : full.values) {
            if (const Option* o = find_option(decl, key, kOptionRun)) {
                if (any && o->type == OptionType::path && !value.empty())
                    out.emplace_back(key, value);
                continue;
            }
            std::string inner;
            const Option* f = find_forward(decl, key, kOptionRun, inner);
            if (!f || (std::string(f->name) == "*") != any) continue;
            const std::string target = full.get(f->choices ? f->choices : "");
            passed[target].values[inner] = value;
            given[target][inner] = key;
        }
    for (const Option& f : decl)  // a target passed nothing still reads its own defaults
        if (f.type == OptionType::forward && (f.flags & kOptionRun))
            passed.try_emplace(full.get(f.choices ? f.choices : ""));
    for (const auto& [target, sub] : passed) {
        if (target.empty()) continue;
        for (const auto& [inner, file] : cached(target).file_options(sub)) {
            const auto g = given[target].find(inner);
            out.emplace_back(g == given[target].end() ? inner : g->second, file);
        }
    }
    return out;
}

}  // namespace seqalloc
