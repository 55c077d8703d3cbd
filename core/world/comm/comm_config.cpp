// core/world/comm/comm_config.cpp — scenario keys of the communication models.
#include "core/world/comm/comm_config.hpp"

#include <cmath>
#include <iterator>
#include <span>

#include "core/world/comm/channel.hpp"

namespace seqalloc::comm {

// Each enum's names, indexed by its value (the enums count 0, 1, 2, ...).
constexpr const char* kModeNames[] = {"ideal", "chain", "aloha"};
constexpr const char* kLossNames[] = {"none", "bernoulli", "gilbert"};
constexpr const char* kDelayNames[] = {"constant", "exponential", "uniform"};

template <class E, std::size_t N>
const char* name_of(E value, const char* const (&names)[N]) noexcept {
    const auto i = static_cast<std::size_t>(value);
    return i < N ? names[i] : "?";
}

const char* to_string(CommMode m) noexcept {
    return name_of(m, kModeNames);
}
const char* to_string(LossModel m) noexcept {
    return name_of(m, kLossNames);
}
const char* to_string(DelayDist d) noexcept {
    return name_of(d, kDelayNames);
}

Tick steps_to_ticks(double steps) noexcept {
    return static_cast<Tick>(std::llround(steps * static_cast<double>(kTicksPerStep)));
}

constexpr CommMode kModes[] = {CommMode::ideal, CommMode::chain, CommMode::aloha};
constexpr LossModel kLossModels[] = {LossModel::none, LossModel::bernoulli, LossModel::gilbert};
constexpr DelayDist kDelayDists[] = {DelayDist::constant, DelayDist::exponential,
                                     DelayDist::uniform};
static_assert(std::size(kModes) == std::size(kModeNames) &&
              std::size(kLossModels) == std::size(kLossNames) &&
              std::size(kDelayDists) == std::size(kDelayNames));
// Found by keys::choice next to the enums: the names a choice key accepts.
constexpr std::span<const CommMode> all_values(CommMode) noexcept {
    return kModes;
}
constexpr std::span<const LossModel> all_values(LossModel) noexcept {
    return kLossModels;
}
constexpr std::span<const DelayDist> all_values(DelayDist) noexcept {
    return kDelayDists;
}

namespace {

using C = CommConfig;
using keys::Open;
// The upper bounds keep every delay exact on the tick clock (int64 ticks, kTicksPerStep per
// step, converted by llround): one delay, timeout or slot of at most 10^6 steps, one airtime
// of at most bytes·8 / (1 bit/s · 10^-3 s/step) ≈ 3·10^11 steps for the largest message.
constexpr double kMaxSteps = 1e6;

// Where a key has an effect (keys::only): the channel exists only with comm != ideal; the
// loss keys need a loss model (the Gilbert ones gilbert), delay_dist a delay, step_seconds an
// airtime; retransmissions happen only on loss.
constexpr bool not_ideal(const C& c) {
    return c.mode != CommMode::ideal;
}
constexpr bool lossy(const C& c) {
    return not_ideal(c) && c.loss_model != LossModel::none;
}
constexpr bool gilbert(const C& c) {
    return not_ideal(c) && c.loss_model == LossModel::gilbert;
}
constexpr bool delayed(const C& c) {
    return not_ideal(c) && c.hop_delay > 0;
}
constexpr bool on_air(const C& c) {
    return not_ideal(c) && c.bitrate > 0;
}
constexpr bool aloha(const C& c) {
    return c.mode == CommMode::aloha;
}
constexpr std::string_view kNotIdeal = "comm != ideal",
                           kLossy = "comm != ideal and loss_model != none",
                           kGilbert = "comm != ideal and loss_model = gilbert";

// Every comm key, in the order of params() and key_help().
constexpr keys::Key<C> kKeys[] = {
    keys::choice<&C::mode>("comm", "how decision information travels"),
    keys::only(keys::choice<&C::loss_model>("loss_model", "per-transmission link loss"), kNotIdeal,
               not_ideal),
    keys::only(keys::real<&C::loss_rate>("loss_rate", 0, 1, "",
                                         "mean loss probability per transmission", Open::upper),
               kLossy, lossy),
    keys::only(keys::real<&C::burst_length>("burst_length", 1, kMaxSteps, "transmissions",
                                            "gilbert: mean bad-state sojourn"),
               kGilbert, gilbert),
    keys::only(keys::real<&C::bad_loss>("gilbert_bad_loss", 0, 1, "",
                                        "gilbert: loss probability in the bad state"),
               kGilbert, gilbert),
    keys::only(keys::real<&C::good_loss>(
                   "gilbert_good_loss", 0, 1, "",
                   "gilbert: loss probability in the good state, below gilbert_bad_loss"),
               kGilbert, gilbert),
    keys::only(
        keys::real<&C::hop_delay>("hop_delay", 0, kMaxSteps, "time steps", "mean per-hop delay"),
        kNotIdeal, not_ideal),
    keys::only(keys::choice<&C::delay_dist>(
                   "delay_dist", "per-hop delay distribution (uniform: on [0, 2 hop_delay])"),
               "comm != ideal and hop_delay > 0", delayed),
    keys::only(keys::real<&C::bitrate>("bitrate", 0, 1e12, "bit/s",
                                       "for size-dependent airtime; 0 = no airtime, else >= 1"),
               kNotIdeal, not_ideal),
    keys::only(keys::real<&C::step_seconds>("step_seconds", 1e-3, kMaxSteps, "s",
                                            "seconds per time step, converts airtime to steps"),
               "comm != ideal and bitrate > 0", on_air),
    keys::only(keys::integer<&C::max_tries>("max_tries", 1, 1000, "",
                                            "transmissions per hop before giving up"),
               kLossy, lossy),
    keys::only(keys::real<&C::timeout>("timeout", 0, kMaxSteps, "time steps",
                                       "time between retransmissions on a hop", Open::lower),
               kLossy, lossy),
    keys::only(keys::integer<&C::header_bytes>("header_bytes", 0, 4096, "bytes",
                                               "per message header (and per beacon)"),
               kNotIdeal, not_ideal),
    keys::only(keys::integer<&C::state_bytes>("state_bytes", 0, 4096, "bytes",
                                              "one robot's local state (position, task status)"),
               kNotIdeal, not_ideal),
    keys::only(keys::integer<&C::action_bytes>("action_bytes", 0, 4096, "bytes",
                                               "one action (eta1, eta2)"),
               kNotIdeal, not_ideal),
    keys::only(keys::real<&C::slot_time>("slot_time", 0, kMaxSteps, "time steps",
                                         "aloha: time per slot; 0 = slots cost no time"),
               "comm = aloha", aloha),
    keys::only(keys::integer<&C::beacon_frames>("beacon_frames", 1, 30, "",
                                                "aloha: beacon frames to estimate contenders"),
               "comm = aloha", aloha),
    keys::only(keys::integer<&C::beacon_slots>("beacon_slots", 1, 4096, "",
                                               "aloha: slots per beacon frame"),
               "comm = aloha", aloha),
    keys::only(keys::integer<&C::max_slots>("aloha_max_slots", 1, 10'000'000, "",
                                            "aloha: cap on data slots of one exchange"),
               "comm = aloha", aloha),
};

void check(bool ok, const char* key, double v, const char* range) {
    if (!ok) throw ConfigError(std::string(key) + " = " + keys::num(v) + ": must be " + range);
}

}  // namespace

keys::Table<CommConfig> comm_keys() noexcept {
    return kKeys;
}

bool set_key(CommConfig& c, std::string_view key, std::string_view v) {
    const keys::Key<C>* k = keys::find(comm_keys(), key);
    if (k) k->set(c, *k, v);
    return k != nullptr;
}

std::vector<std::pair<std::string, std::string>> params(const CommConfig& c) {
    std::vector<std::pair<std::string, std::string>> out;
    out.reserve(std::size(kKeys));
    for (const auto& k : kKeys) out.emplace_back(k.name, k.get(c));
    return out;
}

std::vector<std::pair<std::string, std::string>> key_help() {
    std::vector<std::pair<std::string, std::string>> out;
    out.reserve(std::size(kKeys));
    for (const auto& k : kKeys) out.emplace_back(k.name, keys::help_line(k));
    return out;
}

void validate(const CommConfig& c) {
    keys::check_all(comm_keys(), c);
    // Checks across keys, after every key is in its own range.
    check(c.good_loss < c.bad_loss, "gilbert_good_loss", c.good_loss, "in [0, gilbert_bad_loss)");
    check(c.bitrate == 0 || c.bitrate >= 1, "bitrate", c.bitrate,
          "0 (no airtime) or at least 1 bit/s");
    if (c.loss_model == LossModel::gilbert) {
        check(c.loss_rate >= c.good_loss && c.loss_rate < c.bad_loss, "loss_rate", c.loss_rate,
              "in [gilbert_good_loss, gilbert_bad_loss) for loss_model = gilbert");
        const GilbertParams g =
            GilbertParams::from(c.loss_rate, c.burst_length, c.bad_loss, c.good_loss);
        // The good-state sojourn 1/q must be at least one transmission.
        check(g.p_good_to_bad <= 1.0, "burst_length", c.burst_length,
              "large enough that P(good->bad) = pi_B / (burst_length (1 - pi_B)) <= 1");
    }
}

}  // namespace seqalloc::comm
