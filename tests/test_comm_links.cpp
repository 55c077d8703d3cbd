// tests/test_comm_links.cpp — loss models, delays, airtime, retransmission, config keys.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <utility>

#include "core/world/comm/channel.hpp"
#include "core/world/comm/comm_config.hpp"

using namespace seqalloc;
using namespace seqalloc::comm;

namespace {

struct LossStats {
    double mean = 0;
    double mean_run = 0;  // mean length of a run of consecutive losses
};

LossStats measure(const CommConfig& cfg, std::uint64_t n, std::uint64_t seed) {
    Channel ch(cfg, 2, Rng(seed), Rng(seed + 1));
    std::uint64_t lost = 0, runs = 0;
    bool prev = false;
    for (std::uint64_t i = 0; i < n; ++i) {
        const bool l = !ch.try_link(0, 1, 10);
        lost += l;
        runs += l && !prev;
        prev = l;
    }
    return {static_cast<double>(lost) / static_cast<double>(n),
            runs ? static_cast<double>(lost) / static_cast<double>(runs) : 0.0};
}

}  // namespace

TEST_CASE("Gilbert-Elliott: mean loss is loss_rate, bursts have mean burst_length",
          "[comm][links]") {
    // Losses are correlated (ρ = 1 − q − r up to 0.9), which inflates the variance of the
    // mean about (1+ρ)/(1−ρ) times; 4·10^6 transmissions keep 2% at > 4 sigma.
    struct Case {
        double rate, burst;
    };
    for (Case c : {Case{0.1, 5}, Case{0.05, 2}, Case{0.3, 10}, Case{0.1, 1}, Case{0.2, 3}}) {
        CommConfig cfg;
        cfg.loss_model = LossModel::gilbert;
        cfg.loss_rate = c.rate;
        cfg.burst_length = c.burst;
        REQUIRE_NOTHROW(validate(cfg));
        const GilbertParams g = GilbertParams::from(c.rate, c.burst, 1.0, 0.0);
        CHECK(g.mean_loss() == Approx(c.rate));
        const LossStats s =
            measure(cfg, 4'000'000, static_cast<std::uint64_t>(c.rate * 1000 + c.burst));
        INFO("loss_rate " << c.rate << " burst " << c.burst << ": mean " << s.mean << ", run "
                          << s.mean_run);
        CHECK(s.mean == Approx(c.rate).epsilon(0.02));
        CHECK(s.mean_run == Approx(c.burst).epsilon(0.03));
    }
}

TEST_CASE("Gilbert-Elliott with lossy good state and partial bad state keeps the mean",
          "[comm][links]") {
    CommConfig cfg;
    cfg.loss_model = LossModel::gilbert;
    cfg.loss_rate = 0.1;
    cfg.burst_length = 6;
    cfg.bad_loss = 0.6;
    cfg.good_loss = 0.02;
    REQUIRE_NOTHROW(validate(cfg));
    CHECK(measure(cfg, 4'000'000, 3).mean == Approx(0.1).epsilon(0.02));
}

TEST_CASE("Bernoulli loss: mean and geometric runs", "[comm][links]") {
    CommConfig cfg;
    cfg.loss_model = LossModel::bernoulli;
    cfg.loss_rate = 0.25;
    const LossStats s = measure(cfg, 1'000'000, 8);
    CHECK(s.mean == Approx(0.25).epsilon(0.02));
    CHECK(s.mean_run == Approx(1.0 / 0.75).epsilon(0.02));
    cfg.loss_model = LossModel::none;
    CHECK(measure(cfg, 1000, 8).mean == 0.0);
}

TEST_CASE("Per-hop delay distributions have mean hop_delay; airtime is bytes / bitrate",
          "[comm][links]") {
    CommConfig cfg;
    cfg.hop_delay = 0.02;  // 20 ticks
    for (DelayDist d : {DelayDist::constant, DelayDist::exponential, DelayDist::uniform}) {
        cfg.delay_dist = d;
        Channel ch(cfg, 2, 1, 1);
        double sum = 0;
        constexpr int n = 200'000;
        for (int i = 0; i < n; ++i) sum += static_cast<double>(ch.sample_delay());
        INFO(to_string(d));
        CHECK(sum / n == Approx(20.0).epsilon(0.02));
    }
    cfg.delay_dist = DelayDist::constant;
    cfg.bitrate = 250'000;  // Zigbee
    Channel ch(cfg, 2, 1, 1);
    CHECK(ch.airtime(100) == 4);  // 800 bit / 250 kbit/s = 3.2 ms = 3.2 ticks, rounded up
    CHECK(ch.airtime(0) == 0);
    const HopOutcome h = ch.send_hop(0, 1, 100, 100);
    CHECK(h.delivered);
    CHECK(h.done == 100 + 20 + 4);
    cfg.bitrate = 0;
    CHECK(Channel(cfg, 2, 1, 1).airtime(1000) == 0);
}

TEST_CASE("Retransmission: bounded tries, timeout spacing, give-up tick", "[comm][links]") {
    CommConfig cfg;
    cfg.loss_model = LossModel::bernoulli;
    cfg.loss_rate = 0.5;
    cfg.max_tries = 3;
    cfg.timeout = 0.04;  // 40 ticks
    cfg.hop_delay = 0.01;
    cfg.delay_dist = DelayDist::constant;
    Channel ch(cfg, 3, 42, 0);
    int lost = 0;
    constexpr int n = 100'000;
    std::array<int, 4> by_tries{};
    for (int i = 0; i < n; ++i) {
        const HopOutcome h = ch.send_hop(1, 2, 1000, 20);
        REQUIRE(h.tries >= 1);
        REQUIRE(h.tries <= 3);
        if (h.delivered) {
            ++by_tries[static_cast<std::size_t>(h.tries)];
            REQUIRE(h.done == 1000 + (h.tries - 1) * 40 + 10);
        } else {
            ++lost;
            REQUIRE(h.tries == 3);
            REQUIRE(h.done == 1000 + 3 * 40);
        }
    }
    CHECK(static_cast<double>(lost) / n == Approx(0.125).epsilon(0.05));
    CHECK(static_cast<double>(by_tries[1]) / n == Approx(0.5).epsilon(0.02));
    CHECK(static_cast<double>(by_tries[2]) / n == Approx(0.25).epsilon(0.03));
    CHECK(ch.stats().hops_lost == static_cast<std::uint64_t>(lost));
    CHECK(ch.stats().transmissions == ch.stats().lost_tries + ch.stats().hops_delivered);
}

TEST_CASE("Zero loss and zero delay: every hop delivered at its send tick, first try",
          "[comm][links]") {
    CommConfig cfg;  // the defaults
    Channel ch(cfg, 4, 1, 1);
    Tick t = 0;
    for (int i = 0; i < 1000; ++i) {
        const HopOutcome h = ch.send_hop(i % 4, (i + 1) % 4, t, 64);
        REQUIRE(h.delivered);
        REQUIRE(h.tries == 1);
        REQUIRE(h.done == t);
        t += i % 3;
    }
}

TEST_CASE("Links are reciprocal and independent per pair", "[comm][links]") {
    CommConfig cfg;
    cfg.loss_model = LossModel::gilbert;
    cfg.loss_rate = 0.2;
    cfg.burst_length = 50;
    Channel ch(cfg, 4, 1, 2);
    CHECK(&ch.link(1, 3) == &ch.link(3, 1));
    CHECK(&ch.link(1, 3) != &ch.link(1, 2));
}

TEST_CASE("Config keys: parse, reject, validate, list", "[comm][links]") {
    CommConfig c;
    CHECK(set_key(c, "comm", "chain"));
    CHECK(c.mode == CommMode::chain);
    CHECK(set_key(c, "loss_model", "gilbert"));
    CHECK(set_key(c, "loss_rate", "0.3"));
    CHECK(set_key(c, "burst_length", "2.5"));
    CHECK(set_key(c, "max_tries", "7"));
    CHECK(c.max_tries == 7);
    CHECK_FALSE(set_key(c, "robots", "5"));  // not ours
    CHECK_THROWS_AS(set_key(c, "comm", "carrier_pigeon"), ConfigError);
    CHECK_THROWS_AS(set_key(c, "loss_rate", "abc"), ConfigError);
    CHECK_THROWS_AS(set_key(c, "max_tries", "2.5"), ConfigError);
    CHECK_NOTHROW(validate(c));
    c.loss_rate = 0.6;
    c.burst_length = 1;  // needs P(good→bad) = 1.5: infeasible
    CHECK_THROWS_AS(validate(c), ConfigError);
    c.loss_rate = 1.0;
    CHECK_THROWS_AS(validate(c), ConfigError);
    const auto p = params(CommConfig{});
    CHECK(p.size() == key_help().size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        CommConfig d;
        CHECK(p[i].first == key_help()[i].first);
        CHECK(set_key(d, p[i].first, p[i].second));  // every key round-trips
    }
    CHECK(steps_to_ticks(0.0125) == 13);
    // Fixed order and text (run_param storage and scenario hashes depend on them).
    REQUIRE(p.size() == 19);
    CHECK(p.front() == std::pair<std::string, std::string>{"comm", "ideal"});
    CHECK(p[2] == std::pair<std::string, std::string>{"loss_rate", "0"});
    CHECK(p[11] == std::pair<std::string, std::string>{"timeout", "0.05"});
    CHECK(p.back() == std::pair<std::string, std::string>{"aloha_max_slots", "100000"});
    CHECK(key_help().back().second ==
          "aloha: cap on data slots of one exchange (default 100000); only when comm = aloha");
    CommConfig e;
    auto error_of = [&e](const char* key, const char* value) {
        try {
            set_key(e, key, value);
        } catch (const ConfigError& x) {
            return std::string(x.what());
        }
        return std::string();
    };
    CHECK(error_of("delay_dist", "gauss") ==
          "delay_dist = gauss: must be one of constant | exponential | uniform");
    CHECK(error_of("hop_delay", "1x") == "hop_delay = 1x: must be a number in [0, 1000000]");
    CHECK(error_of("aloha_max_slots", "2.5") ==
          "aloha_max_slots = 2.5: must be an integer in [1, 10000000]");
}
