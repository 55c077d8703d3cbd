#include "core/scenario.hpp"

#include <cmath>
#include <fmt/format.h>

#include "core/sha256.hpp"

namespace seqalloc {

ScenarioDef default_scenario() { return ScenarioDef{}; }

int ScenarioDef::reach() const { return static_cast<int>(std::lround(comm_range / segment_length)); }

ScenarioInfo ScenarioDef::info() const {
    ScenarioInfo i;
    i.segments = segments;
    i.reach = reach();
    i.move_steps = move_steps;
    i.robots = robots;
    i.high_every = high_every;
    i.mu_low = mu_low;
    i.mu_high = mu_high;
    i.mu_leak = mu_leak;
    i.p_leak = p_leak;
    i.alpha = alpha;
    return i;
}

namespace {
std::string num(double v) { return fmt::format("{}", v); }  // shortest round-trip form

void check_int(const char* field, long v, long lo, long hi) {
    if (v < lo || v > hi) throw InputError(fmt::format("{} = {}: must be an integer in [{}, {}]", field, v, lo, hi));
}
void check_real(const char* field, double v, double lo, double hi, bool lo_open = false) {
    const bool bad = !std::isfinite(v) || v > hi || (lo_open ? v <= lo : v < lo);
    if (bad)
        throw InputError(fmt::format("{} = {}: must be a number in {}{}, {}]", field, v, lo_open ? "(" : "[", lo, hi));
}
}  // namespace

void validate(const ScenarioDef& d) {
    check_int("segments", d.segments, 1, 1'000'000);
    check_real("segment_length", d.segment_length, 0.0, 1e9, true);
    check_real("comm_range", d.comm_range, 0.0, 1e9, true);
    const double k = d.comm_range / d.segment_length;
    if (std::fabs(k - std::round(k)) > 1e-9 * std::max(1.0, k) || std::round(k) < 1.0)
        throw InputError(fmt::format(
            "comm_range / segment_length = {} / {} = {}: must be a whole number >= 1 (k = l_wc / l_seg, eq. (4))",
            d.comm_range, d.segment_length, k));
    if (std::round(k) > 1000) throw InputError(fmt::format("comm_range / segment_length = {}: must be at most 1000", k));
    check_int("move_steps", d.move_steps, 1, 1'000'000);
    check_int("robots", d.robots, 2, 4096);
    check_int("high_every", d.high_every, 1, 1'000'000);
    check_real("mu_low", d.mu_low, 0.0, 1e9);
    check_real("mu_high", d.mu_high, 0.0, 1e9);
    check_real("mu_leak", d.mu_leak, 0.0, 1e9);
    check_real("p_leak", d.p_leak, 0.0, 1.0);
    check_real("alpha", d.alpha, 0.0, 100.0);
    try {
        comm::validate(d.comm);
    } catch (const comm::ConfigError& e) {
        throw InputError(e.what());
    }
}

std::vector<std::pair<std::string, std::string>> ScenarioDef::params() const {
    std::vector<std::pair<std::string, std::string>> out = {
        {"name", name},
        {"segments", std::to_string(segments)},
        {"segment_length", num(segment_length)},
        {"comm_range", num(comm_range)},
        {"move_steps", std::to_string(move_steps)},
        {"robots", std::to_string(robots)},
        {"high_every", std::to_string(high_every)},
        {"mu_low", num(mu_low)},
        {"mu_high", num(mu_high)},
        {"mu_leak", num(mu_leak)},
        {"p_leak", num(p_leak)},
        {"alpha", num(alpha)},
        {"seed", std::to_string(seed)},
    };
    if (comm.mode != comm::CommMode::ideal)
        for (auto& kv : comm::params(comm)) out.push_back(std::move(kv));
    return out;
}

std::string ScenarioDef::hash() const {
    std::string canon;
    for (const auto& [k, v] : params()) {
        if (k == "name" || k == "seed") continue;
        canon += k + "=" + v + "\n";
    }
    return sha256_hex(canon);
}

}  // namespace seqalloc
