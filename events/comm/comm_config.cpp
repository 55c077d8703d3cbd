// events/comm/comm_config.cpp — scenario keys of the communication models.
#include "events/comm/comm_config.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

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

template <class E, std::size_t N>
E to_enum(std::string_view key, std::string_view v, const E (&all)[N]) {
    for (E e : all)
        if (v == to_string(e)) return e;
    std::string allowed;
    for (E e : all) allowed += (allowed.empty() ? "" : " | ") + std::string(to_string(e));
    throw ConfigError(str(key) + " = " + str(v) + ": must be one of " + allowed);
}

void check(bool ok, const char* key, double v, const char* range) {
    if (!ok) throw ConfigError(std::string(key) + " = " + num(v) + ": must be " + range);
}

}  // namespace

bool set_key(CommConfig& c, std::string_view key, std::string_view v) {
    static constexpr CommMode modes[] = {CommMode::ideal, CommMode::chain, CommMode::aloha};
    static constexpr LossModel losses[] = {LossModel::none, LossModel::bernoulli, LossModel::gilbert};
    static constexpr DelayDist dists[] = {DelayDist::constant, DelayDist::exponential, DelayDist::uniform};
    if (key == "comm") c.mode = to_enum(key, v, modes);
    else if (key == "loss_model") c.loss_model = to_enum(key, v, losses);
    else if (key == "loss_rate") c.loss_rate = to_double(key, v);
    else if (key == "burst_length") c.burst_length = to_double(key, v);
    else if (key == "gilbert_bad_loss") c.bad_loss = to_double(key, v);
    else if (key == "gilbert_good_loss") c.good_loss = to_double(key, v);
    else if (key == "hop_delay") c.hop_delay = to_double(key, v);
    else if (key == "delay_dist") c.delay_dist = to_enum(key, v, dists);
    else if (key == "bitrate") c.bitrate = to_double(key, v);
    else if (key == "step_seconds") c.step_seconds = to_double(key, v);
    else if (key == "max_tries") c.max_tries = to_int(key, v);
    else if (key == "timeout") c.timeout = to_double(key, v);
    else if (key == "header_bytes") c.header_bytes = to_int(key, v);
    else if (key == "state_bytes") c.state_bytes = to_int(key, v);
    else if (key == "action_bytes") c.action_bytes = to_int(key, v);
    else if (key == "slot_time") c.slot_time = to_double(key, v);
    else if (key == "beacon_frames") c.beacon_frames = to_int(key, v);
    else if (key == "beacon_slots") c.beacon_slots = to_int(key, v);
    else if (key == "aloha_max_slots") c.max_slots = to_int(key, v);
    else return false;
    return true;
}

std::vector<std::pair<std::string, std::string>> params(const CommConfig& c) {
    return {
        {"comm", to_string(c.mode)},
        {"loss_model", to_string(c.loss_model)},
        {"loss_rate", num(c.loss_rate)},
        {"burst_length", num(c.burst_length)},
        {"gilbert_bad_loss", num(c.bad_loss)},
        {"gilbert_good_loss", num(c.good_loss)},
        {"hop_delay", num(c.hop_delay)},
        {"delay_dist", to_string(c.delay_dist)},
        {"bitrate", num(c.bitrate)},
        {"step_seconds", num(c.step_seconds)},
        {"max_tries", std::to_string(c.max_tries)},
        {"timeout", num(c.timeout)},
        {"header_bytes", std::to_string(c.header_bytes)},
        {"state_bytes", std::to_string(c.state_bytes)},
        {"action_bytes", std::to_string(c.action_bytes)},
        {"slot_time", num(c.slot_time)},
        {"beacon_frames", std::to_string(c.beacon_frames)},
        {"beacon_slots", std::to_string(c.beacon_slots)},
        {"aloha_max_slots", std::to_string(c.max_slots)},
    };
}

std::vector<std::pair<std::string, std::string>> key_help() {
    return {
        {"comm", "ideal | chain | aloha: how decision information travels (default ideal)"},
        {"loss_model", "none | bernoulli | gilbert: per-transmission link loss (default none)"},
        {"loss_rate", "mean loss probability per transmission, [0, 1) (default 0)"},
        {"burst_length", "gilbert: mean bad-state sojourn in transmissions, >= 1 (default 4)"},
        {"gilbert_bad_loss", "gilbert: loss probability in the bad state (default 1)"},
        {"gilbert_good_loss", "gilbert: loss probability in the good state (default 0)"},
        {"hop_delay", "mean per-hop delay in time steps, >= 0 (default 0)"},
        {"delay_dist", "constant | exponential | uniform (on [0, 2 hop_delay]) (default exponential)"},
        {"bitrate", "bit/s for size-dependent airtime; 0 = no airtime (default 0)"},
        {"step_seconds", "seconds per time step, converts airtime to steps (default 1)"},
        {"max_tries", "transmissions per hop before giving up, >= 1 (default 4)"},
        {"timeout", "time steps between retransmissions on a hop, > 0 (default 0.05)"},
        {"header_bytes", "bytes per message header (default 8)"},
        {"state_bytes", "bytes of one robot's local state (default 16)"},
        {"action_bytes", "bytes of one action (default 2)"},
        {"slot_time", "aloha: time steps per slot, >= 0 (default 0)"},
        {"beacon_frames", "aloha: beacon frames to estimate contenders, >= 1 (default 6)"},
        {"beacon_slots", "aloha: slots per beacon frame, >= 1 (default 16)"},
        {"aloha_max_slots", "aloha: cap on data slots of one exchange (default 100000)"},
    };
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
