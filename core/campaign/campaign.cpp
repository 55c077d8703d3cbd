#include "core/campaign/campaign.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "core/config/ini.hpp"
#include "core/config/scenario_io.hpp"
#include "core/config/sha256.hpp"

namespace seqalloc {

namespace fs = std::filesystem;
using keys::escaped;

namespace {

// Every run is held in memory with its key, so a file that would expand past this (a list or
// range multiplied out by mistake) is refused before anything is expanded.
constexpr std::uint64_t kMaxRuns = 10'000'000;
// Values of one key (lists and lo..hi ranges together).
constexpr std::size_t kMaxValues = 1'000'000;
// Points (combinations of swept values, over all experiments). Each is held with its scenario
// and prepared (its plugin, scenario hash, bounds) one by one, at a few kB and some 100 us:
// a campaign of more is refused before any point is made, so that any accepted campaign
// expands (and dry-runs) in about a second. Seeds are swept with replications instead.
constexpr std::uint64_t kMaxPoints = 10'000;

std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
    return a != 0 && b > UINT64_MAX / a ? UINT64_MAX : a * b;
}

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

bool is_scenario_key(const std::string& k) {
    const auto& keys = scenario_keys();
    return k != "name" && std::find(keys.begin(), keys.end(), k) != keys.end();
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

// Keys whose values name files or folders (the python plugin's `path`): resolved against the
// campaign folder when relative.
bool is_file_option(const std::string& k) {
    auto ends = [&](const char* suf) {
        const std::string s(suf);
        return k.size() >= s.size() && k.compare(k.size() - s.size(), s.size(), s) == 0;
    };
    return k == "model" || k == "path" || ends(".path") || ends("_file") || ends("_path") ||
           ends("_model");
}

std::vector<std::string> expand_values(const std::string& key, const std::string& text) {
    std::vector<std::string> out;
    if (trim(text).empty()) throw InputError(fmt::format("{}: empty value", escaped(key)));
    const auto too_many = [&] {
        return InputError(
            fmt::format("{} = {}: at most 10^6 values in all", escaped(key), escaped(text)));
    };
    for (const auto& item : split_list(text)) {
        if (out.size() >= kMaxValues) throw too_many();
        if (item.empty())
            throw InputError(fmt::format("{} = {}: empty item in the list (form: a, b, c)",
                                         escaped(key), escaped(text)));
        const auto dots = item.find("..");
        auto integer_like = [](const std::string& t) {
            const std::size_t b = (!t.empty() && (t[0] == '-' || t[0] == '+')) ? 1 : 0;
            return t.size() > b && t.find_first_not_of("0123456789", b) == std::string::npos;
        };
        // "lo..hi" with integers is a range; anything else with ".." (a path like ../m.bin)
        // is a value.
        if (dots == std::string::npos || dots == 0 || !integer_like(trim(item.substr(dots + 2))) ||
            !integer_like(trim(item.substr(0, dots)))) {
            out.push_back(item);
            continue;
        }
        const std::string lo_text = trim(item.substr(0, dots)),
                          hi_text = trim(item.substr(dots + 2));
        constexpr long long kMin = std::numeric_limits<long long>::min(),
                            kMax = std::numeric_limits<long long>::max();
        long long lo = 0, hi = 0;
        try {
            lo = parse_integer(key, lo_text, kMin, kMax);
            hi = parse_integer(key, hi_text, kMin, kMax);
        } catch (const InputError&) {
            throw InputError(
                fmt::format("{} = {}: a range is lo..hi with integers lo <= hi in [{}, {}]",
                            escaped(key), escaped(item), kMin, kMax));
        }
        // The count in unsigned arithmetic: hi - lo overflows a long long across the range.
        const std::uint64_t span = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo);
        if (hi < lo || span >= 1'000'000)
            throw InputError(fmt::format(
                "{} = {}: a range is lo..hi with integers lo <= hi (at most 10^6 values)",
                escaped(key), escaped(item)));
        const auto count = static_cast<std::size_t>(span) + 1;
        if (out.size() + count > kMaxValues) throw too_many();
        for (std::size_t i = 0; i < count; ++i)  // lo + i <= hi: no step past the top
            out.push_back(std::to_string(lo + static_cast<long long>(i)));
    }
    return out;
}

std::string join_options(const std::map<std::string, std::string>& options) {
    std::string text;
    for (const auto& [k, v] : options) text += (text.empty() ? "" : ";") + k + "=" + v;
    return text;
}

namespace {
// The identity of a point's runs up to the run number: the same for each of its runs.
std::string point_identity(const CampaignPoint& p) {
    std::string id = "seqalloc-run-v1\n";
    for (const auto& [k, v] : p.scenario.params()) id += "scenario." + k + "=" + v + "\n";
    id += "policy=" + p.policy + "\n";
    for (const auto& [k, v] : p.policy_options) id += "policy." + k + "=" + v + "\n";
    return id;
}
// The identity's last line: what a run adds to its point's identity.
std::string run_line(std::uint64_t run_number) {
    return "run=" + std::to_string(run_number) + "\n";
}
std::string with_run(const std::string& point_id, std::uint64_t run_number) {
    return point_id + run_line(run_number);
}
}  // namespace

std::string run_identity(const CampaignPoint& p, std::uint64_t run_number) {
    return with_run(point_identity(p), run_number);
}

void CampaignRuns::add_point(std::string point_id) {
    point_prefixes_.push_back(std::make_shared<const Sha256Prefix>(point_id));
}

void CampaignRuns::add(std::size_t point, std::uint64_t first, std::uint64_t count) {
    if (count == 0) return;
    segments_.push_back({size_, point, first});
    size_ += static_cast<std::size_t>(count);
}

CampaignRun CampaignRuns::locate(std::size_t index) const {
    const auto it = std::upper_bound(segments_.begin(), segments_.end(), index,
                                     [](std::size_t i, const Segment& s) { return i < s.start; });
    const Segment& s = *std::prev(it);
    return {index, s.point, s.first + (index - s.start), {}};
}

CampaignRun CampaignRuns::operator[](std::size_t index) const {
    CampaignRun r = locate(index);
    r.key = point_prefixes_[r.point]->hex(run_line(r.run_number));
    return r;
}

Campaign load_campaign(const std::string& path) {
    const std::string text = read_input_file(path, "campaign file " + path);
    Campaign c = parse_campaign(text, fs::path(path).parent_path().string(), path);
    c.path = path;
    if (c.name.empty()) c.name = fs::path(path).stem().string();
    return c;
}

namespace {

// Runs `f`; an InputError it throws gets the file and line in front.
template <class F>
void at_line(const std::string& origin, int line, F&& f) {
    try {
        f();
    } catch (const InputError& err) {
        throw ini_error(origin, line, err.what());
    }
}

// One experiment: its section's keys over the [campaign] keys.
struct Experiment {
    std::string name;
    std::vector<IniEntry> entries;
    int line = 0;  // of its section header
};

// Merge: `name` is the campaign's; every further section inherits the [campaign] keys and
// overrides or adds its own. Without further sections [campaign] is the one experiment.
// `train` entries of [campaign] go to `train`, not to the experiments.
std::vector<Experiment> merge_sections(const std::vector<IniSection>& sections, Campaign& c,
                                       const std::string& origin, std::vector<IniEntry>& train) {
    std::vector<IniEntry> defaults;
    for (const auto& e : sections[0].entries) {
        if (e.key == "train") {
            train.push_back(e);
            continue;
        }
        if (e.key != "name") {
            defaults.push_back(e);
            continue;
        }
        at_line(origin, e.line, [&] { keys::require_text("name", e.value); });
        if (e.value.find_first_of(" \t/\\") != std::string::npos)
            throw ini_error(
                origin, e.line,
                fmt::format("name = {}: one word without spaces or slashes", escaped(e.value)));
        c.name = e.value;
    }
    if (sections.size() == 1) return {{"campaign", defaults, sections[0].line}};
    std::vector<Experiment> experiments;
    for (std::size_t s = 1; s < sections.size(); ++s) {
        std::vector<IniEntry> merged = defaults;
        for (const auto& e : sections[s].entries) {
            if (e.key == "name")
                throw ini_error(origin, e.line,
                                "'name' belongs in [campaign] (the campaign's name)");
            if (e.key == "train")
                throw ini_error(origin, e.line,
                                "'train' belongs in [campaign] (how the campaign's models are "
                                "made)");
            auto it = std::find_if(merged.begin(), merged.end(),
                                   [&](const IniEntry& m) { return m.key == e.key; });
            if (it != merged.end())
                *it = e;
            else
                merged.push_back(e);
        }
        experiments.push_back({sections[s].name, std::move(merged), sections[s].line});
    }
    return experiments;
}

// The policies named by the `policy` keys of `entries` (without the optional mark '?').
void add_policies(const std::vector<IniEntry>& entries, std::set<std::string>& out) {
    for (const auto& e : entries)
        if (e.key == "policy")
            for (auto v : expand_values("policy", e.value)) {
                if (!v.empty() && v.back() == '?') v.pop_back();
                out.insert(v);
            }
}

struct Dim {
    std::string key;
    std::vector<std::string> values;
    int line;
};

// What one experiment sweeps: the generic dimensions (scenario, policy, scenario keys,
// policy_opt.*), each policy's own options and the replications.
struct Plan {
    std::uint64_t replications = 1;
    std::uint64_t first_run = 0;
    std::vector<Dim> dims;
    std::map<std::string, std::vector<Dim>> own;  // per policy: "<policy>.<key>"
};

std::string known_keys() {
    std::string known =
        "name, scenario, policy, replications, seed, first_run, scenario_name, train, "
        "policy_opt.KEY, <policy>.KEY";
    for (const auto& k : scenario_keys())
        if (k != "name" && k != "seed") known += ", " + k;
    return known;
}

// A policy as a campaign names it: a plugin name or path with at most one '?' (optional) at
// its end; "?" alone, "greedy??" named no plugin and ran nothing.
void check_policy_value(const std::string& v) {
    const std::string name = !v.empty() && v.back() == '?' ? v.substr(0, v.size() - 1) : v;
    if (name.empty() || name.back() == '?')
        throw InputError(fmt::format(
            "policy = {}: must be a plugin name or path, optionally followed by one '?'",
            escaped(v)));
    keys::require_text("policy", name);
}

// One entry into the plan; throws InputError without the line (the caller adds it).
void plan_entry(Plan& plan, const IniEntry& e, const std::set<std::string>& named,
                const std::set<std::string>& all) {
    const auto dot = e.key.find('.');
    const std::string prefix = dot == std::string::npos ? "" : e.key.substr(0, dot);
    if (e.key == "replications") {
        plan.replications =
            static_cast<std::uint64_t>(parse_integer("replications", e.value, 1, 100'000'000));
    } else if (e.key == "first_run") {
        plan.first_run =
            static_cast<std::uint64_t>(parse_integer("first_run", e.value, 0, 1LL << 62));
    } else if (e.key == "policy") {
        plan.dims.push_back({e.key, expand_values(e.key, e.value), e.line});
        for (const std::string& v : plan.dims.back().values) check_policy_value(v);
    } else if (e.key == "scenario" || e.key == "scenario_name" || is_scenario_key(e.key) ||
               (e.key.rfind("policy_opt.", 0) == 0 && e.key.size() > 11)) {
        plan.dims.push_back({e.key, expand_values(e.key, e.value), e.line});
    } else if (dot != std::string::npos && dot > 0 && dot + 1 < e.key.size() &&
               named.count(prefix)) {
        plan.own[prefix].push_back({e.key.substr(dot + 1), expand_values(e.key, e.value), e.line});
    } else if (dot == std::string::npos ||
               !all.count(prefix)) {  // else: a policy this experiment does not run
        throw InputError(fmt::format("unknown key '{}' (known: {})", escaped(e.key), known_keys()));
    }
}

// What the entries of an experiment say together: its run numbers stay within what `run`
// takes (first_run + replications - 1 <= 2^62), and an option is set once for each policy
// (policy_opt.K and <policy>.K together: one would silently win).
void check_plan(const Plan& plan, const Experiment& ex, const std::string& origin) {
    constexpr std::uint64_t kLastRun = std::uint64_t{1} << 62;
    if (plan.first_run + plan.replications - 1 > kLastRun) {
        const auto it = std::find_if(ex.entries.begin(), ex.entries.end(),
                                     [](const IniEntry& e) { return e.key == "first_run"; });
        throw ini_error(
            origin, it == ex.entries.end() ? ex.line : it->line,
            fmt::format("[{}]: first_run + replications - 1 = {}: must be at most {}",
                        escaped(ex.name), plan.first_run + plan.replications - 1, kLastRun));
    }
    for (const auto& [policy, dims] : plan.own)
        for (const Dim& own : dims)
            for (const Dim& all : plan.dims)
                if (all.key == "policy_opt." + own.key)
                    throw ini_error(
                        origin, own.line,
                        fmt::format("[{}]: {}.{} and {} (line {}) both set option {} of {}; give "
                                    "one",
                                    escaped(ex.name), escaped(policy), escaped(own.key),
                                    escaped(all.key), all.line, escaped(own.key), escaped(policy)));
}

Plan plan_experiment(const Experiment& ex, const std::set<std::string>& all_policies,
                     int campaign_line, const std::string& origin) {
    std::set<std::string> named;
    add_policies(ex.entries, named);
    if (std::none_of(ex.entries.begin(), ex.entries.end(),
                     [](const IniEntry& e) { return e.key == "policy"; }))
        throw ini_error(
            origin, campaign_line,
            fmt::format("[{}]: no 'policy' key (e.g. policy = greedy)", escaped(ex.name)));
    Plan plan;
    for (const auto& e : ex.entries)
        at_line(origin, e.line, [&] { plan_entry(plan, e, named, all_policies); });
    check_plan(plan, ex, origin);
    return plan;
}

// A scenario key the campaign gives: its entry's line, and for a key of a scenario file the
// file (named by the `scenario =` entry on that line).
struct Given {
    int line = 0;
    std::string file;  // "" for the campaign's own entry
    std::string key;
    auto operator<=>(const Given&) const = default;
};
// Whether each given key has an effect in at least one run it is given to (docs/campaigns.md).
using Effects = std::map<Given, bool>;

void note_effects(Effects& effects, const CampaignPoint& p, const Plan& plan,
                  const std::string& file, const std::vector<std::string>& file_keys) {
    for (std::size_t d = 0; d < plan.dims.size(); ++d) {
        const Dim& dim = plan.dims[d];
        if (dim.key == "scenario")
            for (const std::string& k : file_keys)
                effects[{dim.line, file, k}] |= key_effective(p.scenario, k);
        else if (is_scenario_key(dim.key))
            effects[{dim.line, "", dim.key}] |= key_effective(p.scenario, dim.key);
    }
}

// Refuses the first given key (by line) that has no effect in any run it was given to.
void refuse_ineffective(const Effects& effects, const std::string& origin) {
    for (const auto& [g, any] : effects) {
        if (any) continue;
        const std::string what =
            fmt::format("{}{}: has no effect in any run it is given to; it applies only when {}",
                        g.file.empty() ? "" : "scenario = " + escaped(g.file) + ": ", g.key,
                        key_condition(g.key));
        throw ini_error(origin, g.line, what);
    }
}

// The point of one combination of the generic dimensions: its scenario (defaults, the
// file, then the campaign's keys) and its policy; the policy's own options come later.
// Scenario files by path, each read once, with the keys each file gives.
struct ScannedFile {
    ScenarioDef def;
    std::vector<std::string> keys;
};
using ScenarioFiles = std::map<std::string, ScannedFile>;

CampaignPoint base_point(const std::string& experiment, const Plan& plan,
                         const std::vector<std::size_t>& idx, const std::string& base_dir,
                         const std::string& origin, Effects& effects, ScenarioFiles& files) {
    CampaignPoint p;
    p.experiment = experiment;
    p.scenario = default_scenario();
    std::vector<std::string> file_keys;
    std::string file;
    for (std::size_t d = 0; d < plan.dims.size(); ++d)  // the file first: the keys lie over it
        if (plan.dims[d].key == "scenario")
            at_line(origin, plan.dims[d].line, [&] {
                const std::string path = resolve(base_dir, plan.dims[d].values[idx[d]]);
                auto it = files.find(path);
                if (it == files.end()) {
                    ScannedFile f;
                    f.def = read_scenario_file(path, "scenario =", &f.keys);
                    it = files.emplace(path, std::move(f)).first;
                }
                p.scenario = it->second.def;
                file_keys = it->second.keys;
                file = plan.dims[d].values[idx[d]];
            });
    for (std::size_t d = 0; d < plan.dims.size(); ++d) {
        const Dim& dim = plan.dims[d];
        const std::string& v = dim.values[idx[d]];
        if (dim.key == "policy")
            p.policy = v;
        else if (dim.key == "scenario_name")
            at_line(origin, dim.line, [&] { set_scenario_key(p.scenario, "name", v); });
        else if (dim.key.rfind("policy_opt.", 0) == 0)
            p.policy_options.emplace_back(dim.key.substr(11), v);
        else if (dim.key != "scenario")
            at_line(origin, dim.line, [&] { apply_scenario_key(p.scenario, dim.key, v); });
    }
    try {
        validate(p.scenario);
    } catch (const InputError& err) {
        throw InputError(
            fmt::format("{}, [{}]: {}", escaped(origin, 4096), escaped(experiment), err.what()));
    }
    note_effects(effects, p, plan, file, file_keys);
    p.policy_optional = !p.policy.empty() && p.policy.back() == '?';
    if (p.policy_optional) p.policy.pop_back();
    // A plugin given by path (PolicyLibrary::open's rule) is found as scenario files are.
    const bool by_path = p.policy.find('/') != std::string::npos || p.policy.ends_with(".so");
    p.policy_resolved = by_path ? resolve(base_dir, p.policy) : p.policy;
    return p;
}

// The run numbers [lo, hi) a point identity has had, disjoint and in order.
using Covered = std::vector<std::pair<std::uint64_t, std::uint64_t>>;

// [lo, hi) less what `covered` holds, as ordered intervals.
Covered subtract(const Covered& covered, std::uint64_t lo, std::uint64_t hi) {
    Covered out;
    std::uint64_t at = lo;
    for (const auto& [a, b] : covered) {
        if (b <= at) continue;
        if (a >= hi) break;
        if (a > at) out.emplace_back(at, a);
        at = std::max(at, b);
        if (at >= hi) break;
    }
    if (at < hi) out.emplace_back(at, hi);
    return out;
}

void cover(Covered& covered, std::uint64_t lo, std::uint64_t hi) {
    covered.emplace_back(lo, hi);
    std::sort(covered.begin(), covered.end());
    Covered merged;
    for (const auto& iv : covered) {
        if (!merged.empty() && iv.first <= merged.back().second)
            merged.back().second = std::max(merged.back().second, iv.second);
        else
            merged.push_back(iv);
    }
    covered = std::move(merged);
}

// The points of the policy's own options (a second product) and their runs; a run asked
// for before (by an earlier experiment) is dropped.
void add_points(Campaign& c, const CampaignPoint& base, const Plan& plan,
                const std::string& base_dir, std::map<std::string, Covered>& seen) {
    static const std::vector<Dim> kNone;
    const auto own = plan.own.find(base.policy);
    const std::vector<Dim>& pdims = own == plan.own.end() ? kNone : own->second;
    std::vector<std::size_t> pidx(pdims.size(), 0);
    for (bool more = true; more; more = next_combination(pidx, pdims)) {
        CampaignPoint p = base;
        std::map<std::string, std::string> opts(base.policy_options.begin(),
                                                base.policy_options.end());
        for (std::size_t d = 0; d < pdims.size(); ++d)
            opts[pdims[d].key] = pdims[d].values[pidx[d]];
        p.policy_options.clear();
        for (const auto& [k, v] : opts) {
            p.policy_options.emplace_back(k, v);
            p.policy_options_resolved.emplace_back(k, is_file_option(k) ? resolve(base_dir, v) : v);
        }
        p.policy_config_text = join_options(opts);
        const std::size_t point_index = c.points.size();
        std::string point_id = point_identity(p);
        // The run numbers of this identity no earlier point has (a run's key is its identity
        // and run number, so these are the runs not asked for before), in order.
        Covered& covered = seen[point_id];
        const auto fresh = subtract(covered, plan.first_run, plan.first_run + plan.replications);
        c.duplicates_dropped += static_cast<std::size_t>(plan.replications);
        for (const auto& [lo, hi] : fresh)
            c.duplicates_dropped -= static_cast<std::size_t>(hi - lo);
        if (fresh.empty()) continue;
        for (const auto& [lo, hi] : fresh) c.runs.add(point_index, lo, hi - lo);
        cover(covered, plan.first_run, plan.first_run + plan.replications);
        c.runs.add_point(std::move(point_id));
        c.points.push_back(std::move(p));
    }
}

// At most how many points an experiment expands to (before duplicates are dropped).
std::uint64_t planned_points(const Plan& plan) {
    std::uint64_t points = 1, own = 1;
    for (const Dim& d : plan.dims) points = saturating_mul(points, d.values.size());
    for (const auto& [policy, dims] : plan.own) {
        std::uint64_t n = 1;
        for (const Dim& d : dims) n = saturating_mul(n, d.values.size());
        own = std::max(own, n);
    }
    return saturating_mul(points, own);
}

// Every experiment's plan; a campaign that would expand to more than kMaxPoints points or
// kMaxRuns runs is refused here, before any point is made.
std::vector<Plan> plan_campaign(const std::vector<Experiment>& experiments,
                                const std::set<std::string>& all_policies, int campaign_line,
                                const std::string& where) {
    std::vector<Plan> plans;
    std::uint64_t points = 0, runs = 0;
    for (const auto& ex : experiments) {
        plans.push_back(plan_experiment(ex, all_policies, campaign_line, where));
        const std::uint64_t n = planned_points(plans.back());
        points += std::min(n, kMaxPoints + 1);
        runs += std::min(saturating_mul(n, plans.back().replications), kMaxRuns + 1);
        if (runs > kMaxRuns)
            throw ini_error(where, ex.line,
                            fmt::format("[{}]: the campaign expands to more than {} runs (points "
                                        "x replications); split it into several campaigns",
                                        escaped(ex.name), kMaxRuns));
        if (points > kMaxPoints)
            throw ini_error(where, ex.line,
                            fmt::format("[{}]: the campaign has more than {} points (combinations "
                                        "of swept values); sweep the run number with "
                                        "replications rather than seed, or split it",
                                        escaped(ex.name), kMaxPoints));
    }
    return plans;
}

// One `train` entry (`MODEL: ARGS; MODEL: ARGS`) into recipes; paths resolved like options.
void add_recipes(Campaign& c, const IniEntry& e, const std::string& base_dir,
                 const std::string& origin) {
    std::istringstream items(e.value);
    for (std::string item; std::getline(items, item, ';');) {
        item = trim(item);
        const auto colon = item.find(':');
        const std::string model = colon == std::string::npos ? "" : trim(item.substr(0, colon));
        ModelRecipe r{resolve(base_dir, model), {}};
        std::istringstream words(colon == std::string::npos ? "" : item.substr(colon + 1));
        for (std::string w; words >> w;) {
            if (w == "--out" || w == "--db" || w == "--no-store" || w.rfind("--out=", 0) == 0 ||
                w.rfind("--db=", 0) == 0)
                throw ini_error(origin, e.line,
                                fmt::format("train = {}: {} is the campaign's (the model path "
                                            "and the campaign's database)",
                                            escaped(item), escaped(w)));
            const bool scenario = !r.args.empty() && r.args.back() == "--scenario";
            r.args.push_back(scenario ? resolve(base_dir, w) : w);
        }
        if (model.empty() || r.args.empty())
            throw ini_error(origin, e.line,
                            fmt::format("train = {}: each entry is MODEL: seqalloc train "
                                        "arguments, entries separated by ';' (e.g. m.bin: "
                                        "--policy dqn --scenario case1.ini)",
                                        escaped(item)));
        for (const ModelRecipe& o : c.recipes)
            if (o.model == r.model)
                throw ini_error(origin, e.line,
                                fmt::format("train: model {} has two entries", escaped(model)));
        c.recipes.push_back(std::move(r));
    }
}

}  // namespace

std::vector<MissingModel> missing_models(const Campaign& c) {
    std::vector<MissingModel> out;
    for (const CampaignPoint& pt : c.points)
        for (const auto& [k, v] : pt.policy_options_resolved) {
            std::error_code ec;
            if (!is_file_option(k) || v.empty() || fs::exists(v, ec)) continue;
            auto it = std::find_if(out.begin(), out.end(),
                                   [&](const MissingModel& m) { return m.model == v; });
            if (it == out.end()) {
                MissingModel m{v, {}, nullptr};
                for (const ModelRecipe& r : c.recipes)
                    if (r.model == v) m.recipe = &r;
                it = out.insert(out.end(), std::move(m));
            }
            if (std::find(it->policies.begin(), it->policies.end(), pt.policy) ==
                it->policies.end())
                it->policies.push_back(pt.policy);
        }
    return out;
}

Campaign parse_campaign(const std::string& text, const std::string& base_dir,
                        const std::string& origin) {
    Campaign c;
    c.text = text;
    const std::string where = "campaign file " + origin;
    const std::vector<IniSection> sections = read_ini(text, where, "campaign");
    std::vector<IniEntry> train;
    const std::vector<Experiment> experiments = merge_sections(sections, c, where, train);
    for (const IniEntry& e : train) add_recipes(c, e, base_dir, where);
    // Policies named anywhere: "<policy>.KEY" of a policy another experiment uses is not an error.
    std::set<std::string> all_policies;
    for (const auto& ex : experiments) add_policies(ex.entries, all_policies);
    const std::vector<Plan> plans =
        plan_campaign(experiments, all_policies, sections[0].line, where);
    std::map<std::string, Covered> seen;  // point identity -> run numbers it has
    Effects effects;
    ScenarioFiles files;
    for (std::size_t e = 0; e < experiments.size(); ++e) {
        const Plan& plan = plans[e];
        // Cartesian product of the generic dimensions, first dimension outermost.
        std::vector<std::size_t> idx(plan.dims.size(), 0);
        for (bool more = true; more; more = next_combination(idx, plan.dims))
            add_points(c,
                       base_point(experiments[e].name, plan, idx, base_dir, where, effects, files),
                       plan, base_dir, seen);
    }
    refuse_ineffective(effects, where);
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
        throw InputError(fmt::format("--shard {}: must be i/N with 0 <= i < N (e.g. 0/4 ... 3/4)",
                                     escaped(text)));
    }
    return s;
}

bool in_shard(std::size_t run_index, Shard s) noexcept {
    return s.count <= 1 ||
           run_index % static_cast<std::size_t>(s.count) == static_cast<std::size_t>(s.index);
}

std::vector<std::size_t> shard_runs(const Campaign& c, Shard s) {
    std::vector<std::size_t> out;
    for (std::size_t i = 0; i < c.runs.size(); ++i)
        if (in_shard(i, s)) out.push_back(i);
    return out;
}

}  // namespace seqalloc
