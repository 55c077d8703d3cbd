#include "core/campaign.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/scenario_io.hpp"
#include "core/sha256.hpp"

namespace seqalloc {

namespace fs = std::filesystem;

namespace {

// Steps the index of a Cartesian product to the next combination, last dimension fastest;
// false after the last one.
template <class Dims>
bool next_combination(std::vector<std::size_t>& idx, const Dims& dims) {
    for (std::size_t d = dims.size(); d-- > 0;) {
        if (++idx[d] < dims[d].values.size()) return true;
        idx[d] = 0;
    }
    return false;
}

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) return "";
    const auto e = s.find_last_not_of(" \t\r");
    return s.substr(b, e - b + 1);
}

struct Entry {
    std::string key, value;
    int line = 0;
};

struct Section {
    std::string name;
    int line = 0;
    std::vector<Entry> entries;
};

bool is_scenario_key(const std::string& k) {
    const auto& keys = scenario_keys();
    return k != "name" && std::find(keys.begin(), keys.end(), k) != keys.end();
}

// Keys whose values name files: resolved against the campaign folder when relative.
bool is_file_option(const std::string& k) {
    auto ends = [&](const char* suf) {
        const std::string s(suf);
        return k.size() >= s.size() && k.compare(k.size() - s.size(), s.size(), s) == 0;
    };
    return k == "model" || ends("_file") || ends("_path") || ends("_model");
}

std::string resolve(const std::string& base, const std::string& p) {
    if (p.empty() || fs::path(p).is_absolute() || base.empty()) return p;
    return (fs::path(base) / p).lexically_normal().string();
}

std::vector<std::string> split_list(const std::string& text) {
    std::vector<std::string> out;
    std::string cur;
    std::istringstream in(text);
    while (std::getline(in, cur, ',')) out.push_back(trim(cur));
    if (!text.empty() && text.back() == ',') out.push_back("");
    return out;
}

}  // namespace

std::vector<std::string> expand_values(const std::string& key, const std::string& text) {
    std::vector<std::string> out;
    if (trim(text).empty()) throw InputError(fmt::format("{}: empty value", key));
    for (const auto& item : split_list(text)) {
        if (item.empty()) throw InputError(fmt::format("{} = {}: empty item in the list (form: a, b, c)", key, text));
        const auto dots = item.find("..");
        auto integer_like = [](const std::string& t) {
            const std::size_t b = (!t.empty() && (t[0] == '-' || t[0] == '+')) ? 1 : 0;
            return t.size() > b && t.find_first_not_of("0123456789", b) == std::string::npos;
        };
        // "lo..hi" with integers is a range; anything else with ".." (a path like ../m.bin) is a value.
        if (dots == std::string::npos || dots == 0 || !integer_like(trim(item.substr(dots + 2))) ||
            !integer_like(trim(item.substr(0, dots)))) {
            out.push_back(item);
            continue;
        }
        const std::string lo_text = trim(item.substr(0, dots)), hi_text = trim(item.substr(dots + 2));
        long long lo = 0, hi = 0;
        try {
            lo = parse_integer(key, lo_text, -(1LL << 53), 1LL << 53);
            hi = parse_integer(key, hi_text, -(1LL << 53), 1LL << 53);
        } catch (const InputError&) {
            throw InputError(fmt::format("{} = {}: a range is lo..hi with integers lo <= hi", key, item));
        }
        if (hi < lo || hi - lo >= 1'000'000)
            throw InputError(fmt::format("{} = {}: a range is lo..hi with integers lo <= hi (at most 10^6 values)", key,
                                         item));
        for (long long v = lo; v <= hi; ++v) out.push_back(std::to_string(v));
    }
    return out;
}

std::string join_options(const std::map<std::string, std::string>& options) {
    std::string text;
    for (const auto& [k, v] : options) text += (text.empty() ? "" : ";") + k + "=" + v;
    return text;
}

std::string run_identity(const CampaignPoint& p, std::uint64_t run_number) {
    std::string id = "seqalloc-run-v1\n";
    for (const auto& [k, v] : p.scenario.params()) id += "scenario." + k + "=" + v + "\n";
    id += "policy=" + p.policy + "\n";
    for (const auto& [k, v] : p.policy_options) id += "policy." + k + "=" + v + "\n";
    id += "run=" + std::to_string(run_number) + "\n";
    return id;
}

Campaign load_campaign(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(fmt::format("campaign file {}: no such file or not readable", path));
    std::ostringstream ss;
    ss << in.rdbuf();
    Campaign c = parse_campaign(ss.str(), fs::path(path).parent_path().string(), path);
    c.path = path;
    if (c.name.empty()) c.name = fs::path(path).stem().string();
    return c;
}

Campaign parse_campaign(const std::string& text, const std::string& base_dir, const std::string& origin) {
    Campaign c;
    c.text = text;
    auto fail = [&](int line, const std::string& what) {
        return InputError(fmt::format("campaign file {}, line {}: {}", origin, line, what));
    };

    // 1. Sections and entries.
    std::vector<Section> sections{{"campaign", 0, {}}};
    {
        std::istringstream in(text);
        std::string raw;
        int line = 0;
        while (std::getline(in, raw)) {
            ++line;
            std::string s = raw;
            // Comments: a line starting with # or ;, or " #" / "\t#" inside a line.
            for (std::size_t i = 0; i < s.size(); ++i)
                if (s[i] == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
                    s.resize(i);
                    break;
                }
            s = trim(s);
            if (s.empty() || s[0] == ';') continue;
            if (s.front() == '[') {
                if (s.back() != ']') throw fail(line, fmt::format("'{}': a section header is [name]", s));
                const std::string name = trim(s.substr(1, s.size() - 2));
                if (name.empty()) throw fail(line, "empty section name");
                if (name == "campaign") {
                    if (sections.size() > 1 || sections[0].line != 0)
                        throw fail(line, "[campaign] must come first and only once");
                    sections[0].line = line;
                    continue;
                }
                for (const auto& sec : sections)
                    if (sec.name == name) throw fail(line, fmt::format("section [{}] is given twice", name));
                sections.push_back({name, line, {}});
                continue;
            }
            const auto eq = s.find('=');
            if (eq == std::string::npos) throw fail(line, fmt::format("'{}': expected key = value", s));
            Entry e{trim(s.substr(0, eq)), trim(s.substr(eq + 1)), line};
            if (e.key.empty()) throw fail(line, "empty key");
            for (const auto& o : sections.back().entries)
                if (o.key == e.key)
                    throw fail(line, fmt::format("key '{}' is given twice in [{}] (first on line {})", e.key,
                                                 sections.back().name, o.line));
            sections.back().entries.push_back(e);
        }
    }

    // 2. Campaign-level keys.
    std::vector<Entry> defaults;
    for (const auto& e : sections[0].entries) {
        if (e.key == "name") {
            if (e.value.empty() || e.value.find_first_of(" \t/\\") != std::string::npos)
                throw fail(e.line, fmt::format("name = {}: one word without spaces or slashes", e.value));
            c.name = e.value;
        } else {
            defaults.push_back(e);
        }
    }
    std::vector<std::pair<std::string, std::vector<Entry>>> experiments;
    if (sections.size() == 1) {
        experiments.emplace_back("campaign", defaults);
    } else {
        for (std::size_t s = 1; s < sections.size(); ++s) {
            std::vector<Entry> merged = defaults;
            for (const auto& e : sections[s].entries) {
                if (e.key == "name") throw fail(e.line, "'name' belongs in [campaign] (the campaign's name)");
                auto it = std::find_if(merged.begin(), merged.end(), [&](const Entry& m) { return m.key == e.key; });
                if (it != merged.end()) *it = e;
                else merged.push_back(e);
            }
            experiments.emplace_back(sections[s].name, merged);
        }
    }

    // 3. Expansion.
    // Policies named anywhere: "<policy>.KEY" of a policy another experiment uses is not an error.
    std::set<std::string> all_policies;
    for (const auto& ex : experiments)
        for (const auto& e : ex.second)
            if (e.key == "policy")
                for (auto v : expand_values("policy", e.value)) {
                    if (!v.empty() && v.back() == '?') v.pop_back();
                    all_policies.insert(v);
                }
    std::set<std::string> seen_keys;
    for (const auto& [exp_name, entries] : experiments) {
        std::uint64_t replications = 1;
        std::uint64_t first_run = 0;
        struct Dim {
            std::string key;
            std::vector<std::string> values;
            int line;
        };
        std::vector<Dim> dims;                       // generic: scenario, policy, scenario keys, policy_opt.*
        std::map<std::string, std::vector<Dim>> own;  // per policy: "<policy>.<key>"
        std::set<std::string> policies_named;
        bool has_policy = false;
        for (const auto& e : entries)
            if (e.key == "policy") {
                has_policy = true;
                for (auto v : expand_values("policy", e.value)) {
                    if (!v.empty() && v.back() == '?') v.pop_back();
                    policies_named.insert(v);
                }
            }
        if (!has_policy) throw fail(sections[0].line, fmt::format("[{}]: no 'policy' key (e.g. policy = greedy)", exp_name));
        for (const auto& e : entries) {
            try {
                if (e.key == "replications") {
                    replications = static_cast<std::uint64_t>(parse_integer("replications", e.value, 1, 100'000'000));
                } else if (e.key == "first_run") {
                    first_run = static_cast<std::uint64_t>(parse_integer("first_run", e.value, 0, 1LL << 62));
                } else if (e.key == "scenario" || e.key == "policy" || e.key == "scenario_name" || is_scenario_key(e.key)) {
                    dims.push_back({e.key, expand_values(e.key, e.value), e.line});
                } else if (e.key.rfind("policy_opt.", 0) == 0 && e.key.size() > 11) {
                    dims.push_back({e.key, expand_values(e.key, e.value), e.line});
                } else if (const auto dot = e.key.find('.');
                           dot != std::string::npos && dot > 0 && dot + 1 < e.key.size() &&
                           policies_named.count(e.key.substr(0, dot))) {
                    own[e.key.substr(0, dot)].push_back({e.key.substr(dot + 1), expand_values(e.key, e.value), e.line});
                } else if (const auto dot2 = e.key.find('.');
                           dot2 != std::string::npos && all_policies.count(e.key.substr(0, dot2))) {
                    // an option of a policy this experiment does not run
                } else {
                    std::string known = "name, scenario, policy, replications, seed, first_run, scenario_name, "
                                        "policy_opt.KEY, <policy>.KEY";
                    for (const auto& k : scenario_keys())
                        if (k != "name" && k != "seed") known += ", " + k;
                    throw InputError(fmt::format("unknown key '{}' (known: {})", e.key, known));
                }
            } catch (const InputError& err) {
                if (std::string(err.what()).rfind("campaign file", 0) == 0) throw;
                throw fail(e.line, err.what());
            }
        }

        // Cartesian product of the generic dims, first dim outermost.
        std::vector<std::size_t> idx(dims.size(), 0);
        for (bool more = true; more;) {
            CampaignPoint base;
            base.experiment = exp_name;
            std::string policy_text;
            std::string scenario_file;
            std::string scenario_name;
            KeyValues scenario_sets, shared_opts;
            int scen_line = 0;
            for (std::size_t d = 0; d < dims.size(); ++d) {
                const auto& dim = dims[d];
                const std::string& v = dim.values[idx[d]];
                if (dim.key == "scenario") {
                    scenario_file = v;
                    scen_line = dim.line;
                } else if (dim.key == "policy") policy_text = v;
                else if (dim.key == "scenario_name") scenario_name = v;
                else if (dim.key.rfind("policy_opt.", 0) == 0) shared_opts.emplace_back(dim.key.substr(11), v);
                else scenario_sets.emplace_back(dim.key, v);
            }
            // The scenario: defaults, the file, then the campaign's keys.
            ScenarioDef def = default_scenario();
            if (!scenario_file.empty()) {
                po::variables_map vm;
                vm.insert({"scenario", po::variable_value(resolve(base_dir, scenario_file), false)});
                try {
                    def = scenario_from(vm);
                } catch (const InputError& err) {
                    throw fail(scen_line, err.what());
                }
            }
            for (const auto& [k, v] : scenario_sets) {
                try {
                    set_scenario_key(def, k, v);
                } catch (const InputError& err) {
                    int line = 0;
                    for (const auto& dim : dims)
                        if (dim.key == k) line = dim.line;
                    throw fail(line, err.what());
                }
            }
            if (!scenario_name.empty()) set_scenario_key(def, "name", scenario_name);
            try {
                validate(def);
            } catch (const InputError& err) {
                throw InputError(fmt::format("campaign file {}, [{}]: {}", origin, exp_name, err.what()));
            }
            base.scenario = def;
            base.policy_optional = !policy_text.empty() && policy_text.back() == '?';
            if (base.policy_optional) policy_text.pop_back();
            base.policy = policy_text;

            // The policy's own options: a second product.
            const auto& pdims = own[policy_text];
            std::vector<std::size_t> pidx(pdims.size(), 0);
            for (bool pmore = true; pmore;) {
                CampaignPoint p = base;
                std::map<std::string, std::string> opts(shared_opts.begin(), shared_opts.end());
                for (std::size_t d = 0; d < pdims.size(); ++d) opts[pdims[d].key] = pdims[d].values[pidx[d]];
                for (const auto& [k, v] : opts) {
                    p.policy_options.emplace_back(k, v);
                    p.policy_options_resolved.emplace_back(k, is_file_option(k) ? resolve(base_dir, v) : v);
                }
                p.policy_config_text = join_options(opts);
                const std::size_t point_index = c.points.size();
                bool any = false;
                for (std::uint64_t r = first_run; r < first_run + replications; ++r) {
                    const std::string key = sha256_hex(run_identity(p, r));
                    if (!seen_keys.insert(key).second) {
                        ++c.duplicates_dropped;
                        continue;
                    }
                    any = true;
                    c.runs.push_back({c.runs.size(), point_index, r, key});
                }
                if (any) c.points.push_back(std::move(p));
                pmore = next_combination(pidx, pdims);
            }
            more = next_combination(idx, dims);
        }
    }
    return c;
}

Shard parse_shard(const std::string& text) {
    const auto slash = text.find('/');
    Shard s;
    try {
        if (slash == std::string::npos) throw InputError("");
        s.count = static_cast<int>(parse_integer("--shard", text.substr(slash + 1), 1, 1'000'000));
        s.index = static_cast<int>(parse_integer("--shard", text.substr(0, slash), 0, s.count - 1));
    } catch (const InputError&) {
        throw InputError(fmt::format("--shard {}: must be i/N with 0 <= i < N (e.g. 0/4 ... 3/4)", text));
    }
    return s;
}

bool in_shard(std::size_t run_index, Shard s) noexcept {
    return s.count <= 1 || run_index % static_cast<std::size_t>(s.count) == static_cast<std::size_t>(s.index);
}

std::vector<std::size_t> shard_runs(const Campaign& c, Shard s) {
    std::vector<std::size_t> out;
    for (const auto& r : c.runs)
        if (in_shard(r.index, s)) out.push_back(r.index);
    return out;
}

}  // namespace seqalloc
