#include "core/scenario_io.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>

namespace seqalloc {

namespace {
struct KeyDoc {
    const char* key;
    const char* help;
};
constexpr KeyDoc kKeys[] = {
    {"name", "scenario name stored with each run (default: the file's stem, or case1)"},
    {"segments", "n_s, number of segments, one task each (default 300)"},
    {"segment_length", "l_seg in metres (default 3)"},
    {"comm_range", "l_wc in metres; l_wc / l_seg must be whole (default 12)"},
    {"move_steps", "n_l, time steps to move one segment (default 1)"},
    {"robots", "n_r, number of robots, >= 2 (default 5)"},
    {"high_every", "l_sens: segment i is high-load when i % l_sens == 0 (default 5)"},
    {"mu_low", "mu_l, mean low load in time steps (default 2)"},
    {"mu_high", "mu_h, mean high load (default 25)"},
    {"mu_leak", "mu_lek, mean load of a leaking segment (default 50)"},
    {"p_leak", "p_lek, probability that a segment leaks, in [0,1] (default 0.005)"},
    {"alpha", "sigma = alpha * mu (default 0.2)"},
    {"seed", "campaign seed; run r uses streams of (seed, r) (default 1)"},
};
}  // namespace

const std::vector<std::string>& scenario_keys() {
    static const std::vector<std::string> keys = [] {
        std::vector<std::string> k;
        for (const auto& d : kKeys) k.emplace_back(d.key);
        for (const auto& [key, help] : comm::key_help()) k.push_back(key);
        return k;
    }();
    return keys;
}

void add_scenario_options(po::options_description& desc) {
    desc.add_options()("scenario", po::value<std::string>()->value_name("FILE"),
                       "INI scenario file (keys as below; command-line flags override it)");
    for (const auto& d : kKeys) desc.add_options()(d.key, po::value<std::string>()->value_name("V"), d.help);
    // Communication (issue 5, docs/protocols.md): comm = ideal | chain | aloha and its models.
    static const auto comm_help = comm::key_help();
    for (const auto& [key, help] : comm_help)
        desc.add_options()(key.c_str(), po::value<std::string>()->value_name("V"), help.c_str());
}

long long parse_integer(const std::string& field, const std::string& text, long long lo, long long hi) {
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
        throw InputError(fmt::format("{} = {}: must be an integer in [{}, {}]", field, text, lo, hi));
    return v;
}

double parse_real(const std::string& field, const std::string& text) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v))
        throw InputError(fmt::format("{} = {}: must be a finite number", field, text));
    return v;
}

void set_scenario_key(ScenarioDef& d, const std::string& key, const std::string& v) {
    constexpr long long kMaxInt = std::numeric_limits<int>::max();
    if (key == "name") {
        if (v.empty()) throw InputError("name: must not be empty");
        d.name = v;
    } else if (key == "segments") d.segments = static_cast<int>(parse_integer(key, v, 1, 1'000'000));
    else if (key == "segment_length") d.segment_length = parse_real(key, v);
    else if (key == "comm_range") d.comm_range = parse_real(key, v);
    else if (key == "move_steps") d.move_steps = static_cast<int>(parse_integer(key, v, 1, 1'000'000));
    else if (key == "robots") d.robots = static_cast<int>(parse_integer(key, v, 2, 4096));
    else if (key == "high_every") d.high_every = static_cast<int>(parse_integer(key, v, 1, kMaxInt));
    else if (key == "mu_low") d.mu_low = parse_real(key, v);
    else if (key == "mu_high") d.mu_high = parse_real(key, v);
    else if (key == "mu_leak") d.mu_leak = parse_real(key, v);
    else if (key == "p_leak") d.p_leak = parse_real(key, v);
    else if (key == "alpha") d.alpha = parse_real(key, v);
    else if (key == "seed") d.seed = static_cast<std::uint64_t>(parse_integer(key, v, 0, std::numeric_limits<long long>::max()));
    else {
        bool known = false;
        try {
            known = comm::set_key(d.comm, key, v);
        } catch (const comm::ConfigError& e) {
            throw InputError(e.what());
        }
        if (!known) throw InputError(fmt::format("unknown scenario key '{}'", key));
    }
}

ScenarioDef scenario_from(const po::variables_map& cli) {
    ScenarioDef def = default_scenario();
    // Command line first: po::store keeps the first value it sees, so the file cannot
    // override a flag.
    for (const auto& key : scenario_keys())
        if (cli.count(key)) set_scenario_key(def, key, cli[key].as<std::string>());
    if (cli.count("scenario")) {
        const std::string file = cli["scenario"].as<std::string>();
        std::ifstream in(file);
        if (!in) throw InputError(fmt::format("--scenario {}: no such file or not readable", file));
        po::options_description keys;
        for (const auto& k : scenario_keys()) keys.add_options()(k.c_str(), po::value<std::string>());
        po::parsed_options parsed(nullptr);
        try {
            parsed = po::parse_config_file(in, keys, false);
        } catch (const po::error& e) {
            std::string known;
            for (const auto& k : scenario_keys()) known += (known.empty() ? "" : ", ") + k;
            throw InputError(fmt::format("scenario file {}: {} (known keys: {})", file, e.what(), known));
        }
        ScenarioDef from_file = default_scenario();
        from_file.name = std::filesystem::path(file).stem().string();
        std::vector<std::string> seen;
        for (const auto& opt : parsed.options) {
            if (opt.value.empty()) continue;
            if (std::find(seen.begin(), seen.end(), opt.string_key) != seen.end())
                throw InputError(fmt::format("scenario file {}: key '{}' is given twice", file, opt.string_key));
            seen.push_back(opt.string_key);
            try {
                set_scenario_key(from_file, opt.string_key, opt.value.front());
            } catch (const InputError& e) {
                throw InputError(fmt::format("scenario file {}: {}", file, e.what()));
            }
        }
        // Now lay the command line over the file.
        for (const auto& key : scenario_keys())
            if (cli.count(key)) set_scenario_key(from_file, key, cli[key].as<std::string>());
        def = from_file;
    }
    validate(def);
    return def;
}

}  // namespace seqalloc
