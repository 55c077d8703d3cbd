#include "core/config/scenario.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/config/sha256.hpp"

namespace seqalloc {

ScenarioDef default_scenario() {
    return ScenarioDef{};
}

int ScenarioDef::reach() const {
    return static_cast<int>(std::lround(comm_range / segment_length));
}

ScenarioInfo ScenarioDef::info() const {
    ScenarioInfo i = model;
    i.reach = reach();
    return i;
}

namespace {
using D = ScenarioDef;
using I = ScenarioInfo;
using keys::Open;
constexpr double kMaxReal = 1e9;
// repair and failure_work act on failures only (keys::only).
bool failing(const D& d) {
    return d.failure.on();
}
constexpr std::string_view kFailing = "mtbf > 0 or failures != none";

constexpr keys::Key<D> kKeys[] = {
    keys::text<&D::name>("name",
                         "scenario name stored with each run; a file's stem when read from a file"),
    keys::integer<&D::model, &I::segments>("segments", 1, 1'000'000, "",
                                           "n_s, number of segments, one task each"),
    keys::real<&D::segment_length>("segment_length", 0, kMaxReal, "m", "l_seg, length of a segment",
                                   Open::lower),
    keys::real<&D::comm_range>(
        "comm_range", 0, kMaxReal, "m",
        "l_wc, communication range; l_wc / l_seg must be a whole number in [1, 1000]", Open::lower),
    keys::integer<&D::model, &I::move_steps>("move_steps", 1, 1'000'000, "time steps",
                                             "n_l, time to move one segment"),
    keys::integer<&D::model, &I::robots>("robots", 2, 4096, "", "n_r, number of robots"),
    keys::integer<&D::model, &I::high_every>("high_every", 1, 1'000'000, "",
                                             "l_sens: segment i is high-load when i % l_sens == 0"),
    keys::real<&D::model, &I::mu_low>("mu_low", 0, kMaxReal, "time steps", "mu_l, mean low load"),
    keys::real<&D::model, &I::mu_high>("mu_high", 0, kMaxReal, "time steps",
                                       "mu_h, mean high load"),
    keys::real<&D::model, &I::mu_leak>("mu_leak", 0, kMaxReal, "time steps",
                                       "mu_lek, mean load of a leaking segment"),
    keys::real<&D::model, &I::p_leak>("p_leak", 0, 1, "",
                                      "p_lek, probability that a segment leaks"),
    keys::real<&D::model, &I::alpha>("alpha", 0, 100, "",
                                     "sigma = alpha * mu, the load's standard deviation"),
    keys::real<&D::failure, &FailureConfig::mtbf>(
        "mtbf", 0, kMaxFailureSteps, "time steps",
        "mean time between failures of each robot (exponential lifetimes); 0 = none drawn (else >= "
        "0.001)"),
    keys::text<&D::failure, &FailureConfig::scripted>(
        "failures",
        "scripted robot failures time:robot, comma-separated (120:3, 400:1); none = off"),
    keys::only(keys::real<&D::failure, &FailureConfig::repair>(
                   "repair", 0, kMaxFailureSteps, "time steps",
                   "time until a failed robot rejoins where it stopped; 0 = never (else >= 0.001)"),
               kFailing, failing),
    keys::only(
        keys::choice<&D::failure, &FailureConfig::work>(
            "failure_work", "work done on a task when its robot fails: lost (start over) | kept"),
        kFailing, failing),
    keys::integer<&D::seed>("seed", 0, std::numeric_limits<long long>::max(), "",
                            "campaign seed; run r uses streams of (seed, r)"),
};
}  // namespace

keys::Table<ScenarioDef> scenario_table() noexcept {
    return kKeys;
}

bool is_failure_key(std::string_view key) noexcept {
    return key == "mtbf" || key == "failures" || key == "repair" || key == "failure_work";
}

bool key_effective(const ScenarioDef& d, std::string_view key) {
    if (const auto* k = keys::find(scenario_table(), key)) return keys::effective(*k, d);
    if (const auto* k = keys::find(comm::comm_keys(), key)) return keys::effective(*k, d.comm);
    return true;
}

std::string_view key_condition(std::string_view key) {
    if (const auto* k = keys::find(scenario_table(), key)) return k->when;
    if (const auto* k = keys::find(comm::comm_keys(), key)) return k->when;
    return {};
}

InputError ineffective_error(std::string_view key, std::string_view shown) {
    return InputError(fmt::format("{}: has no effect here; it applies only when {}",
                                  shown.empty() ? key : shown, key_condition(key)));
}

void refuse_ineffective(const ScenarioDef& d, const std::vector<std::string>& given) {
    for (const std::string& key : given)
        if (!key_effective(d, key)) throw ineffective_error(key);
}

void validate(const ScenarioDef& d) {
    keys::check_all(scenario_table(), d);
    const double k = d.comm_range / d.segment_length;
    if (std::fabs(k - std::round(k)) > 1e-9 * std::max(1.0, k) || std::round(k) < 1.0)
        throw InputError(
            fmt::format("comm_range / segment_length = {} / {} = {}: must be a whole number >= 1 "
                        "(k = l_wc / l_seg, eq. (4))",
                        d.comm_range, d.segment_length, k));
    if (std::round(k) > 1000)
        throw InputError(fmt::format("comm_range / segment_length = {}: must be at most 1000", k));
    comm::validate(d.comm);
    if (d.failure.mtbf > 0 && d.failure.mtbf < 1e-3)
        throw InputError(fmt::format(
            "mtbf = {}: must be 0 (none) or in [0.001, 1e+09] time steps (one tick at least)",
            keys::num(d.failure.mtbf)));
    if (d.failure.repair > 0 && d.failure.repair < 1e-3)
        throw InputError(fmt::format(
            "repair = {}: must be 0 (never) or in [0.001, 1e+09] time steps (one tick at least)",
            keys::num(d.failure.repair)));
    (void)parse_scripted_failures(d.failure.scripted, d.model.robots);
}

std::vector<std::pair<std::string, std::string>> ScenarioDef::params() const {
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& k : kKeys)
        if (failure.on() || !is_failure_key(k.name)) out.emplace_back(k.name, k.get(*this));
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
