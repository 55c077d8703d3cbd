// events/comm/comm_config.cpp — scenario keys of the communication models.
#include "events/comm/comm_config.hpp"

#include <charconv>
#include <cmath>
#include <span>
#include <type_traits>

#include "events/comm/channel.hpp"

namespace seqalloc::comm {

const char* to_string(CommMode m) noexcept {
    switch (m) {
        case CommMode::ideal: return "ideal";
        case CommMode::chain: return "chain";
        case CommMode::aloha: return "aloha";
    }
    return "?";
}
const char* to_string(LossModel m) noexcept {
    switch (m) {
        case LossModel::none: return "none";
        case LossModel::bernoulli: return "bernoulli";
        case LossModel::gilbert: return "gilbert";
    }
    return "?";
}
const char* to_string(DelayDist d) noexcept {
    switch (d) {
        case DelayDist::constant: return "constant";
        case DelayDist::exponential: return "exponential";
        case DelayDist::uniform: return "uniform";
    }
    return "?";
}

Tick steps_to_ticks(double steps) noexcept {
    return static_cast<Tick>(std::llround(steps * static_cast<double>(kTicksPerStep)));
}

namespace {

std::string str(std::string_view v) { return std::string(v); }

double to_double(std::string_view key, std::string_view v) {
    double x = 0;
    const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc{} || p != v.data() + v.size() || !std::isfinite(x))
        throw ConfigError(str(key) + " = " + str(v) + ": must be a number");
    return x;
}

int to_int(std::string_view key, std::string_view v) {
    int x = 0;
    const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc{} || p != v.data() + v.size()) throw ConfigError(str(key) + " = " + str(v) + ": must be an integer");
    return x;
}

// Shortest round-trip text of a double, so params() hashes stably.
std::string num(double x) {
    char buf[32];
    const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, x);
    return ec == std::errc{} ? std::string(buf, p) : std::string("nan");
}

constexpr CommMode kModes[] = {CommMode::ideal, CommMode::chain, CommMode::aloha};
constexpr LossModel kLossModels[] = {LossModel::none, LossModel::bernoulli, LossModel::gilbert};
constexpr DelayDist kDelayDists[] = {DelayDist::constant, DelayDist::exponential, DelayDist::uniform};
constexpr std::span<const CommMode> all_values(CommMode) noexcept { return kModes; }
constexpr std::span<const LossModel> all_values(LossModel) noexcept { return kLossModels; }
constexpr std::span<const DelayDist> all_values(DelayDist) noexcept { return kDelayDists; }

template <class E>
E to_enum(std::string_view key, std::string_view v) {
    for (E e : all_values(E{}))
        if (v == to_string(e)) return e;
    std::string allowed;
    for (E e : all_values(E{})) allowed += (allowed.empty() ? "" : " | ") + std::string(to_string(e));
    throw ConfigError(str(key) + " = " + str(v) + ": must be one of " + allowed);
}

// Text of one field's value, both ways: doubles, ints and the enums above.
template <class T>
T parse(std::string_view key, std::string_view v) {
    if constexpr (std::is_same_v<T, double>) return to_double(key, v);
    else if constexpr (std::is_same_v<T, int>) return to_int(key, v);
    else return to_enum<T>(key, v);
}

template <class T>
std::string print(T x) {
    if constexpr (std::is_same_v<T, double>) return num(x);
    else if constexpr (std::is_same_v<T, int>) return std::to_string(x);
    else return to_string(x);
}

void check(bool ok, const char* key, double v, const char* range) {
    if (!ok) throw ConfigError(std::string(key) + " = " + num(v) + ": must be " + range);
}

// One scenario key: its name, its help line and the CommConfig field it sets.
struct Key {
    std::string_view name;
    std::string_view help;
    void (*set)(CommConfig&, std::string_view key, std::string_view value);
    std::string (*get)(const CommConfig&);
};

template <auto Field>
constexpr Key field(std::string_view name, std::string_view help) {
    using T = std::remove_cvref_t<decltype(std::declval<CommConfig&>().*Field)>;
    return {name, help, [](CommConfig& c, std::string_view k, std::string_view v) { c.*Field = parse<T>(k, v); },
            [](const CommConfig& c) { return print(c.*Field); }};
}

// Every comm key, in the order of params() and key_help().
constexpr Key kKeys[] = {
    field<&CommConfig::mode>("comm", "ideal | chain | aloha: how decision information travels (default ideal)"),
    field<&CommConfig::loss_model>("loss_model", "none | bernoulli | gilbert: per-transmission link loss (default none)"),
    field<&CommConfig::loss_rate>("loss_rate", "mean loss probability per transmission, [0, 1) (default 0)"),
    field<&CommConfig::burst_length>("burst_length", "gilbert: mean bad-state sojourn in transmissions, >= 1 (default 4)"),
    field<&CommConfig::bad_loss>("gilbert_bad_loss", "gilbert: loss probability in the bad state (default 1)"),
    field<&CommConfig::good_loss>("gilbert_good_loss", "gilbert: loss probability in the good state (default 0)"),
    field<&CommConfig::hop_delay>("hop_delay", "mean per-hop delay in time steps, >= 0 (default 0)"),
    field<&CommConfig::delay_dist>("delay_dist", "constant | exponential | uniform (on [0, 2 hop_delay]) (default exponential)"),
    field<&CommConfig::bitrate>("bitrate", "bit/s for size-dependent airtime; 0 = no airtime (default 0)"),
    field<&CommConfig::step_seconds>("step_seconds", "seconds per time step, converts airtime to steps (default 1)"),
    field<&CommConfig::max_tries>("max_tries", "transmissions per hop before giving up, >= 1 (default 4)"),
    field<&CommConfig::timeout>("timeout", "time steps between retransmissions on a hop, > 0 (default 0.05)"),
    field<&CommConfig::header_bytes>("header_bytes", "bytes per message header (default 8)"),
    field<&CommConfig::state_bytes>("state_bytes", "bytes of one robot's local state (default 16)"),
    field<&CommConfig::action_bytes>("action_bytes", "bytes of one action (default 2)"),
    field<&CommConfig::slot_time>("slot_time", "aloha: time steps per slot, >= 0 (default 0)"),
    field<&CommConfig::beacon_frames>("beacon_frames", "aloha: beacon frames to estimate contenders, >= 1 (default 6)"),
    field<&CommConfig::beacon_slots>("beacon_slots", "aloha: slots per beacon frame, >= 1 (default 16)"),
    field<&CommConfig::max_slots>("aloha_max_slots", "aloha: cap on data slots of one exchange (default 100000)"),
};

}  // namespace

bool set_key(CommConfig& c, std::string_view key, std::string_view v) {
    for (const Key& k : kKeys)
        if (key == k.name) {
            k.set(c, key, v);
            return true;
        }
    return false;
}

std::vector<std::pair<std::string, std::string>> params(const CommConfig& c) {
    std::vector<std::pair<std::string, std::string>> out;
    out.reserve(std::size(kKeys));
    for (const Key& k : kKeys) out.emplace_back(k.name, k.get(c));
    return out;
}

std::vector<std::pair<std::string, std::string>> key_help() {
    std::vector<std::pair<std::string, std::string>> out;
    out.reserve(std::size(kKeys));
    for (const Key& k : kKeys) out.emplace_back(k.name, k.help);
    return out;
}

void validate(const CommConfig& c) {
    check(c.loss_rate >= 0 && c.loss_rate < 1, "loss_rate", c.loss_rate, "in [0, 1)");
    check(c.burst_length >= 1, "burst_length", c.burst_length, ">= 1");
    check(c.bad_loss >= 0 && c.bad_loss <= 1, "gilbert_bad_loss", c.bad_loss, "in [0, 1]");
    check(c.good_loss >= 0 && c.good_loss < c.bad_loss, "gilbert_good_loss", c.good_loss, "in [0, gilbert_bad_loss)");
    check(c.hop_delay >= 0, "hop_delay", c.hop_delay, ">= 0");
    check(c.bitrate >= 0, "bitrate", c.bitrate, ">= 0");
    check(c.step_seconds > 0, "step_seconds", c.step_seconds, "> 0");
    check(c.max_tries >= 1 && c.max_tries <= 1000, "max_tries", c.max_tries, "in [1, 1000]");
    check(c.timeout > 0, "timeout", c.timeout, "> 0");
    check(c.header_bytes >= 0, "header_bytes", c.header_bytes, ">= 0");
    check(c.state_bytes >= 0, "state_bytes", c.state_bytes, ">= 0");
    check(c.action_bytes >= 0, "action_bytes", c.action_bytes, ">= 0");
    check(c.slot_time >= 0, "slot_time", c.slot_time, ">= 0");
    check(c.beacon_frames >= 1 && c.beacon_frames <= 30, "beacon_frames", c.beacon_frames, "in [1, 30]");
    check(c.beacon_slots >= 1, "beacon_slots", c.beacon_slots, ">= 1");
    check(c.max_slots >= 1, "aloha_max_slots", c.max_slots, ">= 1");
    if (c.loss_model == LossModel::gilbert) {
        check(c.loss_rate >= c.good_loss && c.loss_rate < c.bad_loss, "loss_rate", c.loss_rate,
              "in [gilbert_good_loss, gilbert_bad_loss) for loss_model = gilbert");
        const GilbertParams g = GilbertParams::from(c.loss_rate, c.burst_length, c.bad_loss, c.good_loss);
        // The good-state sojourn 1/q must be at least one transmission.
        check(g.p_good_to_bad <= 1.0, "burst_length", c.burst_length,
              "large enough that P(good->bad) = pi_B / (burst_length (1 - pi_B)) <= 1");
    }
}

}  // namespace seqalloc::comm
