// tests/test_comm_chain.cpp — chain state aggregation (Fig. 6) and action passing (Fig. 3).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "core/world/comm/aloha.hpp"
#include "core/world/comm/chain_protocol.hpp"

using namespace seqalloc;
using namespace seqalloc::comm;
using V = std::vector<int>;

namespace {

V line(int n, int spacing) {
    V p(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = i * spacing;
    return p;
}

}  // namespace

TEST_CASE("Zero loss, zero delay: zero-latency deliveries in order, full knowledge",
          "[comm][chain]") {
    CommConfig cfg;                // defaults: no loss, no delay, no airtime
    const V pos{12, 0, 8, 4, 16};  // ids out of position order: rear is 1, front is 4
    CommGraph g(pos, 4);
    Channel ch(cfg, 5, 1, 1);
    const ChainRound r = run_chain_round({pos, {}, 7000, 0}, g, ch);
    CHECK(r.latency() == 0);
    CHECK(r.aggregation_done == 7000);
    REQUIRE(r.messages.size() == 8);  // 4 state messages then 4 action messages
    for (const MessageHop& m : r.messages) {
        CHECK(m.delivered);
        CHECK(m.tries == 1);
        CHECK(m.send == 7000);
        CHECK(m.deliver == 7000);
    }
    // Aggregation runs front to rear: 4 → 0 → 2 → 3 → 1, one more state each time.
    const V agg_from{4, 0, 2, 3}, agg_to{0, 2, 3, 1};
    for (std::size_t i = 0; i < 4; ++i) {
        CHECK(r.messages[i].kind == MessageKind::state);
        CHECK(r.messages[i].hop_from == agg_from[i]);
        CHECK(r.messages[i].hop_to == agg_to[i]);
        CHECK(r.messages[i].states == static_cast<int>(i) + 1);
        CHECK(r.messages[i].bytes == cfg.header_bytes + static_cast<int>(i + 1) * cfg.state_bytes);
    }
    // Actions rear to front, one more action each time.
    for (std::size_t i = 4; i < 8; ++i) {
        CHECK(r.messages[i].kind == MessageKind::action);
        CHECK(r.messages[i].actions == static_cast<int>(i) - 3);
    }
    CHECK(r.decide_order == V{1, 3, 2, 0, 4});
    for (int d = 0; d < 5; ++d) CHECK(r.decide_at[static_cast<std::size_t>(d)] == 7000);
    for (int a = 0; a < 5; ++a)
        for (int b = 0; b < 5; ++b) CHECK(r.knows_state(a, b));
    CHECK(r.knows_action(4, 1));
    CHECK_FALSE(r.knows_action(1, 4));  // the front robot decides last
    CHECK(r.stale_decisions() == 0);
    CHECK(r.counters.messages == 8);
    CHECK(r.counters.messages_lost == 0);
}

TEST_CASE("Chain latency is linear in n_r: 2 (n_r - 1) hops", "[comm][chain]") {
    CommConfig cfg;
    cfg.hop_delay = 0.01;  // 10 ticks
    cfg.delay_dist = DelayDist::constant;
    for (int n = 5; n <= 50; n += 5) {
        const V pos = line(n, 3);
        CommGraph g(pos, 4);
        Channel ch(cfg, n, 1, 1);
        const ChainRound r = run_chain_round({pos, {}, 0, 0}, g, ch);
        CHECK(r.latency() == 2 * (n - 1) * 10);
        CHECK(r.aggregation_done == (n - 1) * 10);
    }
    // Random delays: mean latency over rounds fits a line in n_r with slope 2·hop_delay.
    cfg.delay_dist = DelayDist::exponential;
    std::vector<double> xs, ys;
    for (int n = 5; n <= 50; n += 5) {
        const V pos = line(n, 3);
        CommGraph g(pos, 4);
        Channel ch(cfg, n, 5, static_cast<std::uint64_t>(n));
        double sum = 0;
        constexpr int rounds = 400;
        for (int k = 0; k < rounds; ++k)
            sum += static_cast<double>(run_chain_round({pos, {}, 0, 0}, g, ch).latency());
        xs.push_back(n);
        ys.push_back(sum / rounds);
    }
    const double mx = std::accumulate(xs.begin(), xs.end(), 0.0) / static_cast<double>(xs.size());
    const double my = std::accumulate(ys.begin(), ys.end(), 0.0) / static_cast<double>(ys.size());
    double sxy = 0, sxx = 0, syy = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
        sxy += (xs[i] - mx) * (ys[i] - my);
        sxx += (xs[i] - mx) * (xs[i] - mx);
        syy += (ys[i] - my) * (ys[i] - my);
    }
    const double slope = sxy / sxx, r2 = sxy * sxy / (sxx * syy);
    INFO("slope " << slope << " ticks per robot, R^2 " << r2);
    CHECK(slope == Approx(20.0).epsilon(0.05));
    CHECK(r2 > 0.995);
}

TEST_CASE("Airtime makes aggregation messages cost more as they grow", "[comm][chain]") {
    CommConfig cfg;
    cfg.bitrate = 250'000;
    cfg.state_bytes = 100;  // 800 bit = 3.2 ticks per state
    const V pos = line(10, 2);
    CommGraph g(pos, 4);
    Channel ch(cfg, 10, 1, 1);
    const ChainRound r = run_chain_round({pos, {}, 0, 0}, g, ch);
    for (std::size_t i = 1; i < 9; ++i) {
        const Tick d_prev = r.messages[i - 1].deliver - r.messages[i - 1].send;
        const Tick d = r.messages[i].deliver - r.messages[i].send;
        CHECK(d >= d_prev);
    }
    CHECK(r.messages[8].deliver - r.messages[8].send >
          r.messages[0].deliver - r.messages[0].send + 20);
}

TEST_CASE("Deciders only: the rear robot heads the chain; busy robots relay", "[comm][chain]") {
    CommConfig cfg;
    cfg.hop_delay = 0.001;
    cfg.delay_dist = DelayDist::constant;
    const V pos{0, 2, 4, 6};
    CommGraph g(pos, 2);  // only consecutive robots linked
    Channel ch(cfg, 4, 1, 1);
    const V deciders{3, 1};
    const ChainRound r = run_chain_round({pos, deciders, 0, 0}, g, ch);
    CHECK(r.decide_at[0] == -1);
    CHECK(r.decide_at[2] == -1);
    CHECK(r.decide_order == V{1, 3});
    CHECK(r.aggregation_done == 3);
    CHECK(r.decide_at[1] == 4);  // rear robot 0 → 1
    CHECK(r.decide_at[3] == 6);  // 1 → 3 over two hops through 2
    // The last message, 1 → 3, is relayed by robot 2.
    const MessageHop& a = r.messages[r.messages.size() - 2];
    const MessageHop& b = r.messages.back();
    CHECK(a.message == b.message);
    CHECK(a.src == 1);
    CHECK(b.dst == 3);
    CHECK(a.hop_to == 2);
    CHECK(b.hop_from == 2);
    CHECK(r.knows_action(3, 1));
    CHECK(r.knows_state(3, 0));
    CHECK(r.stale_decisions() == 0);
}

TEST_CASE("Lost messages: receivers proceed after the retry budget on stale information",
          "[comm][chain]") {
    CommConfig cfg;
    cfg.loss_model = LossModel::bernoulli;
    cfg.loss_rate = 1.0;  // every try lost (outside validate's range on purpose)
    cfg.max_tries = 2;
    cfg.timeout = 0.05;  // 50 ticks
    const V pos = line(4, 2);
    CommGraph g(pos, 4);
    Channel ch(cfg, 4, 1, 1);
    const ChainRound r = run_chain_round({pos, {}, 0, 0}, g, ch);
    CHECK(r.aggregation_done == 3 * 100);
    CHECK(r.latency() == 6 * 100);
    CHECK(r.counters.messages_lost == 6);
    CHECK(r.counters.transmissions == 12);
    CHECK(r.counters.lost_tries == 12);
    CHECK(r.stale_decisions() == 4);
    CHECK(r.knows_state(0, 0));
    CHECK_FALSE(r.knows_state(0, 3));
    CHECK_FALSE(r.knows_action(3, 0));
}

TEST_CASE("Partial loss: knowledge only grows along delivered messages; runs reproduce",
          "[comm][chain]") {
    CommConfig cfg;
    cfg.loss_model = LossModel::gilbert;
    cfg.loss_rate = 0.3;
    cfg.burst_length = 3;
    cfg.max_tries = 1;
    cfg.hop_delay = 0.01;
    const V pos = line(8, 3);
    CommGraph g(pos, 4);
    Channel a(cfg, 8, 9, 9), b(cfg, 8, 9, 9);
    int stale = 0;
    for (int k = 0; k < 200; ++k) {
        const ChainRound ra = run_chain_round({pos, {}, 0, 0}, g, a);
        const ChainRound rb = run_chain_round({pos, {}, 0, 0}, g, b);
        REQUIRE(ra.latency() == rb.latency());
        REQUIRE(ra.messages.size() == rb.messages.size());
        stale += ra.stale_decisions();
        // The rear robot knows robot s's state iff every aggregation hop from s down to it
        // arrived (message i goes from robot 7 − i to 6 − i).
        bool chain_ok = true;
        for (int s = 1; s < 8; ++s) {
            chain_ok = chain_ok && ra.messages[static_cast<std::size_t>(7 - s)].delivered;
            REQUIRE(ra.knows_state(0, s) == chain_ok);
        }
        for (std::size_t i = 1; i < ra.messages.size(); ++i)
            REQUIRE(ra.messages[i].send >= ra.messages[i - 1].send);
    }
    CHECK(stale > 0);
    CHECK(stale < 200 * 8);
}

TEST_CASE("Split graph: unreachable receivers count as lost, without transmissions",
          "[comm][chain]") {
    CommConfig cfg;
    const V pos{0, 2, 20};
    CommGraph g(pos, 4);
    Channel ch(cfg, 3, 1, 1);
    const ChainRound r = run_chain_round({pos, {}, 0, 0}, g, ch);
    CHECK(r.messages[0].tries == 0);
    CHECK_FALSE(r.messages[0].delivered);
    CHECK(r.counters.messages_lost == 2);  // 2 → 1 and 1 → 2
    CHECK_FALSE(r.knows_state(0, 2));
    CHECK(r.knows_state(0, 1));
}

TEST_CASE("Deliveries replayed in time order give every decider what the round says it knew",
          "[comm][chain]") {
    // The kernel applies each message when its delivery event fires (RoundKnowledge::deliver)
    // and lets a robot decide at its decide tick on what has arrived: that must be exactly
    // the knowledge the round records, with loss, delay, relays and decider subsets.
    Rng pick(5);
    int checked = 0;
    for (int trial = 0; trial < 200; ++trial) {
        const int n = 2 + static_cast<int>(pick.below(9));
        const int reach = 1 + static_cast<int>(pick.below(4));
        V pos(static_cast<std::size_t>(n));
        for (int& p : pos) p = static_cast<int>(pick.below(static_cast<std::uint64_t>(n * reach)));
        V deciders;
        for (int r = 0; r < n; ++r)
            if (pick.bernoulli(0.6)) deciders.push_back(r);
        CommConfig cfg;
        cfg.loss_model = LossModel::bernoulli;
        cfg.loss_rate = 0.4 * pick.uniform();
        cfg.hop_delay = trial % 3 == 0 ? 0.0 : 0.05;
        cfg.max_tries = 2;
        CommGraph g(pos, reach);
        Channel ch(cfg, n, 9, static_cast<std::uint64_t>(trial));
        Rng access(static_cast<std::uint64_t>(trial));
        const ChainRound r = trial % 2
                                 ? run_chain_round({pos, deciders, 100, 0}, g, ch)
                                 : run_aloha_round({pos, deciders, 100, 0}, g, ch, access).round;
        RoundKnowledge held = r.before;
        std::size_t next = 0;  // messages are in send order, so in delivery order
        for (int d : r.decide_order) {
            const Tick at = r.decide_at[static_cast<std::size_t>(d)];
            for (; next < r.messages.size() && r.messages[next].deliver <= at; ++next) {
                const MessageHop& m = r.messages[next];
                if (m.delivered && m.hop_to == m.dst) held.deliver(m);
            }
            for (int s = 0; s < n; ++s) {
                INFO("trial " << trial << " decider " << d << " about " << s);
                REQUIRE(held.knows_state(d, s) == r.knows_state(d, s));
                REQUIRE(held.knows_action(d, s) == r.knows_action(d, s));
            }
            ++checked;
        }
    }
    CHECK(checked > 300);
}
