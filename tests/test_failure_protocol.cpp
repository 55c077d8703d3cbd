// Robot failures in the protocol rounds (issue 16, docs/protocols.md "Robot failures"): a
// failed robot neither sends, receives nor relays, and no message crosses a broken gap.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/config/scenario_io.hpp"
#include "core/runtime/batch_runner.hpp"
#include "core/world/comm/aloha.hpp"
#include "core/world/comm/chain_protocol.hpp"
#include "core/world/failure_config.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::comm;
using namespace seqalloc::test;
using V = std::vector<int>;
using Mask = std::vector<std::uint8_t>;

namespace {

bool touches(const MessageHop& m, int r) {
    return m.src == r || m.dst == r || m.hop_from == r || m.hop_to == r;
}

ScenarioDef with_keys(ScenarioDef d,
                      std::initializer_list<std::pair<const char*, const char*>> keys) {
    for (const auto& [k, v] : keys) set_scenario_key(d, k, v);
    validate(d);
    return d;
}

// Checks at every message delivery that its receiver was not failed when the round that
// sent it began (a robot failed then is absent: no hop is scheduled to it).
class NoDeliveryToAbsent final : public EventObserver {
public:
    void on_event(const Simulation& sim, const Event& e) override {
        if (e.type == EventType::decision_round) round_start_ = e.time;
        if (e.type != EventType::message_deliver) return;
        ++deliveries;
        const RobotView& to = sim.robots()[static_cast<std::size_t>(e.robot)];
        if (to.activity == Activity::failed && to.since < round_start_) ++to_absent;
    }
    std::uint64_t deliveries = 0, to_absent = 0;

private:
    Tick round_start_ = 0;
};

}  // namespace

TEST_CASE("comm graph: an absent robot has no link, is in no component, relays no route",
          "[comm][failure]") {
    const V pos{0, 4, 8, 9};
    const Mask absent{0, 1, 0, 0};
    CommGraph g(pos, 4, absent);
    CHECK(g.any_absent());
    CHECK(g.absent_count() == 1);
    CHECK(g.absent(1));
    CHECK(g.degree(1) == 0);
    CHECK_FALSE(g.linked(0, 1));
    CHECK_FALSE(g.linked(1, 2));
    CHECK(g.linked(2, 3));
    CHECK(g.route(0, 2).empty());  // 0 → 8 only through the absent robot
    CHECK(g.components() == V{0, -1, 1, 1});
    CHECK(g.component_count() == 2);
    CHECK_FALSE(g.connected());
    // Back to everyone present: the links of before.
    g.rebuild(pos, 4);
    CHECK_FALSE(g.any_absent());
    CHECK(g.route(0, 2) == V{0, 1, 2});
    CHECK(g.connected());
    // A mask of zeros is no absent robot at all.
    const CommGraph z(pos, 4, Mask{0, 0, 0, 0});
    CHECK_FALSE(z.any_absent());
    CHECK(z.edges() == g.edges());
    // Absent robots need not break a chain: only the present ones count.
    const CommGraph c(V{0, 2, 4, 6}, 4, Mask{0, 1, 0, 0});
    CHECK(c.connected());
    CHECK(c.route(0, 2) == V{0, 2});
}

TEST_CASE("chain round: an absent robot in the middle is never src, dst or relay",
          "[comm][failure]") {
    CommConfig cfg;
    cfg.hop_delay = 0.01;
    cfg.delay_dist = DelayDist::constant;
    const V pos{0, 2, 4, 6, 8};
    const Mask absent{0, 0, 1, 0, 0};
    CommGraph g(pos, 4, absent);
    Channel ch(cfg, 5, 1, 1);
    ChainRequest req{pos, {}, 1000, 0};
    req.absent = absent;
    const ChainRound r = run_chain_round(req, g, ch);
    for (const MessageHop& m : r.messages) CHECK_FALSE(touches(m, 2));
    CHECK(r.counters.messages == 6);  // 2 (4 - 1): the 4 present robots only
    CHECK(r.counters.messages_lost == 0);
    CHECK(r.decide_order == V{0, 1, 3, 4});
    CHECK(r.decide_at[2] == -1);
    CHECK(r.latency() == 6 * 10);
    for (int d : r.decide_order) {
        CHECK_FALSE(r.expects_state(d, 2));
        CHECK_FALSE(r.knows_state(d, 2));
        for (int s : {0, 1, 3, 4}) CHECK(r.knows_state(d, s));
    }
    CHECK(r.stale_decisions() == 0);  // the absent robot's state is not missed
    // Listed as a decider, an absent robot still does not decide.
    const V deciders{2, 4};
    ChainRequest listed = req;
    listed.deciders = deciders;
    Channel ch2(cfg, 5, 1, 1);
    const ChainRound l = run_chain_round(listed, g, ch2);
    CHECK(l.decide_order == V{4});
    for (const MessageHop& m : l.messages) CHECK_FALSE(touches(m, 2));
}

TEST_CASE("chain round: no message crosses a gap wider than k left by an absent robot",
          "[comm][failure]") {
    CommConfig cfg;  // no loss, no delay
    const V pos{0, 3, 6, 9, 12};
    const Mask absent{0, 0, 1, 0, 0};  // 3 → 9 is 6 > k = 4: rear {0, 1}, front {3, 4}
    CommGraph g(pos, 4, absent);
    REQUIRE_FALSE(g.connected());
    Channel ch(cfg, 5, 1, 1);
    ChainRequest req{pos, {}, 0, 0};
    req.absent = absent;
    const ChainRound r = run_chain_round(req, g, ch);
    const auto rear = [](int v) { return v == 0 || v == 1; };
    int unrouted = 0;
    for (const MessageHop& m : r.messages) {
        CHECK_FALSE(touches(m, 2));
        if (m.delivered || m.tries > 0) {  // something was sent on this hop
            CHECK(rear(m.hop_from) == rear(m.hop_to));
            CHECK(std::abs(pos[static_cast<std::size_t>(m.hop_from)] -
                           pos[static_cast<std::size_t>(m.hop_to)]) <= 4);
        } else {
            ++unrouted;
            CHECK(m.tries == 0);
            CHECK(rear(m.src) != rear(m.dst));  // the gap: no route, nothing sent
        }
        if (m.delivered) CHECK(rear(m.src) == rear(m.dst));
    }
    CHECK(unrouted == 2);  // one each phase
    CHECK(r.counters.messages_lost == 2);
    // The front part decides without the rear's states (it keeps its older view), but the
    // absent robot is expected by nobody.
    for (int d : {3, 4}) {
        CHECK_FALSE(r.knows_state(d, 0));
        CHECK_FALSE(r.knows_state(d, 1));
        CHECK(r.knows_state(d, 3));
        CHECK(r.knows_state(d, 4));
        CHECK_FALSE(r.knows_action(d, 0));
        CHECK_FALSE(r.knows_action(d, 1));
    }
    for (int d : {0, 1, 3, 4}) CHECK_FALSE(r.expects_state(d, 2));
    // Every decider misses the other part's states: stale for those, never for robot 2.
    CHECK(r.stale_decisions() == 4);
    // The same split with the whole other part absent too: nothing is missed at all.
    const Mask rear_gone{1, 1, 1, 0, 0};
    CommGraph g2(pos, 4, rear_gone);
    Channel ch2(cfg, 5, 1, 1);
    ChainRequest front{pos, {}, 0, 0};
    front.absent = rear_gone;
    const ChainRound f = run_chain_round(front, g2, ch2);
    CHECK(f.decide_order == V{3, 4});
    CHECK(f.counters.messages_lost == 0);
    CHECK(f.stale_decisions() == 0);
    // Every robot absent: an empty round.
    const Mask all{1, 1, 1, 1, 1};
    CommGraph g3(pos, 4, all);
    ChainRequest none{pos, {}, 0, 0};
    none.absent = all;
    const ChainRound e = run_chain_round(none, g3, ch2);
    CHECK(e.messages.empty());
    CHECK(e.decide_order.empty());
}

TEST_CASE("chain round: an all-zero absent mask is bit-identical to none", "[comm][failure]") {
    CommConfig cfg;
    cfg.loss_model = LossModel::bernoulli;
    cfg.loss_rate = 0.3;
    cfg.hop_delay = 0.05;
    const V pos{12, 0, 8, 4, 16, 14};
    const Mask zeros(pos.size(), 0);
    const CommGraph g(pos, 4), gz(pos, 4, zeros);
    Channel a(cfg, 6, 3, 7), b(cfg, 6, 3, 7);
    ChainRequest rz{pos, {}, 500, 10};
    rz.absent = zeros;
    for (int i = 0; i < 20; ++i) {
        const ChainRound x = run_chain_round({pos, {}, 500, 10}, g, a);
        const ChainRound y = run_chain_round(rz, gz, b);
        REQUIRE(x.messages.size() == y.messages.size());
        for (std::size_t j = 0; j < x.messages.size(); ++j) {
            CHECK(x.messages[j].deliver == y.messages[j].deliver);
            CHECK(x.messages[j].tries == y.messages[j].tries);
        }
        CHECK(x.decide_at == y.decide_at);
        CHECK(x.state_known == y.state_known);
        CHECK(x.state_expected == y.state_expected);
        CHECK(x.counters.bytes == y.counters.bytes);
    }
}

TEST_CASE("ALOHA: absent robots neither beacon, contend nor receive", "[comm][failure]") {
    CommConfig cfg;
    cfg.mode = CommMode::aloha;
    for (int n : {5, 70}) {  // the bit-mask path (≤ 64 robots) and the list path
        V pos(static_cast<std::size_t>(n));
        Mask absent(pos.size(), 0);
        for (int i = 0; i < n; ++i) {
            pos[static_cast<std::size_t>(i)] = 2 * i;
            if (i % 5 == 2) absent[static_cast<std::size_t>(i)] = 1;
        }
        const CommGraph g(pos, 4, absent);
        Rng rng(11);
        const AlohaExchange x = aloha::exchange(g, cfg, rng, nullptr, 0);
        CHECK(x.complete);
        for (int r = 0; r < n; ++r)
            for (int s = 0; s < n; ++s) {
                if (r == s) continue;
                const bool either =
                    absent[static_cast<std::size_t>(r)] || absent[static_cast<std::size_t>(s)];
                if (either) {
                    CHECK(x.state_known[static_cast<std::size_t>(r * n + s)] == 0);
                    CHECK(x.neighbour[static_cast<std::size_t>(r * n + s)] == 0);
                }
            }
        for (int r = 0; r < n; ++r)
            if (absent[static_cast<std::size_t>(r)]) CHECK(x.p[static_cast<std::size_t>(r)] == 0.0);
        // Everyone absent: not one beacon, not one slot.
        const Mask all(pos.size(), 1);
        const CommGraph none(pos, 4, all);
        Rng rng2(11);
        const AlohaExchange y = aloha::exchange(none, cfg, rng2, nullptr, 0);
        CHECK(y.counters.transmissions == 0);
        CHECK(y.counters.messages == 0);
        CHECK(y.data_slots == 0);
        // A mask of zeros: the very same draws as no mask.
        const CommGraph g0(pos, 4), gz(pos, 4, Mask(pos.size(), 0));
        Rng r0(5), rz(5);
        const AlohaExchange a = aloha::exchange(g0, cfg, r0, nullptr, 0);
        const AlohaExchange b = aloha::exchange(gz, cfg, rz, nullptr, 0);
        CHECK(a.counters.transmissions == b.counters.transmissions);
        CHECK(a.data_slots == b.data_slots);
        CHECK(a.state_known == b.state_known);
        CHECK(r0.next_u64() == rz.next_u64());
    }
}

TEST_CASE("ALOHA round: an absent robot takes no part in the action passing", "[comm][failure]") {
    CommConfig cfg;
    cfg.mode = CommMode::aloha;
    const V pos{0, 3, 6, 9, 12};
    const Mask absent{0, 0, 1, 0, 0};
    const CommGraph g(pos, 4, absent);
    Channel ch(cfg, 5, 1, 1);
    Rng access(3);
    ChainRequest req{pos, {}, 0, 0};
    req.absent = absent;
    const AlohaRound r = run_aloha_round(req, g, ch, access);
    CHECK(r.round.decide_order == V{0, 1, 3, 4});
    for (const MessageHop& m : r.round.messages) {
        CHECK_FALSE(touches(m, 2));
        if (m.delivered) CHECK((m.src <= 1) == (m.dst <= 1));  // never across 3 → 9
    }
    for (int d : r.round.decide_order) CHECK_FALSE(r.round.expects_state(d, 2));
    // ALOHA expects only the neighbourhood: across the gap nothing is expected.
    CHECK_FALSE(r.round.expects_state(3, 1));
    CHECK(r.round.expects_state(3, 4));
}

TEST_CASE(
    "failures with comm = chain | aloha: runs end, are deterministic, never deliver to "
    "an absent robot") {
    auto greedy = greedy_library().create({});
    RandomPolicy random;
    std::uint64_t failures = 0, splits = 0, deliveries = 0;
    for (const char* mode : {"chain", "aloha"}) {
        for (const char* loss : {"0", "0.2"}) {
            ScenarioDef d = with_keys(default_scenario(), {{"comm", mode},
                                                           {"loss_model", "bernoulli"},
                                                           {"loss_rate", loss},
                                                           {"hop_delay", "0.05"},
                                                           {"max_tries", "2"}});
            d.model.segments = 120;
            d.model.robots = 6;
            d.failure.mtbf = 300;
            d.failure.repair = 40;
            for (std::uint64_t run = 0; run < 6; ++run) {
                Policy& p = run % 3 == 2 ? static_cast<Policy&>(random) : *greedy;
                NoDeliveryToAbsent obs;
                const RunResult a = simulate_one(d, p, run, &obs);
                const RunResult b = simulate_one(d, p, run);
                INFO(mode << " loss " << loss << " run " << run);
                CHECK((a.status == RunStatus::ok || a.status == RunStatus::failed));
                CHECK(a.trace_hash == b.trace_hash);
                CHECK(a.comm.messages == b.comm.messages);
                CHECK(a.comm.stale_decisions == b.comm.stale_decisions);
                CHECK(a.comm.messages_delivered + a.comm.messages_lost == a.comm.messages);
                CHECK(obs.to_absent == 0);
                failures += a.failure.failures;
                splits += a.failure.splits;
                deliveries += obs.deliveries;
            }
        }
    }
    CHECK(failures > 0);
    CHECK(splits > 0);
    CHECK(deliveries > 0);
}

TEST_CASE("failures without repair and scripted failures with comm: runs end, no timeout") {
    auto greedy = greedy_library().create({});
    for (const char* mode : {"chain", "aloha"}) {
        ScenarioDef d = with_keys(default_scenario(), {{"comm", mode}, {"hop_delay", "0.05"}});
        d.model.segments = 100;
        d.model.robots = 5;
        // Robot 2 fails early (a gap the rear must close), then the rear robot, then all.
        d.failure.scripted = "30:2, 60:0, 90:1, 91:3, 92:4";
        for (std::uint64_t run = 0; run < 3; ++run) {
            const RunResult a = simulate_one(d, *greedy, run);
            INFO(mode << " run " << run);
            CHECK(a.status == RunStatus::failed);  // every robot failed for good
            CHECK(a.failure.failures == 5);
            CHECK(a.trace_hash == simulate_one(d, *greedy, run).trace_hash);
        }
        d.failure.scripted = "none";
        d.failure.mtbf = 150;  // lifetimes short beside the run: robots fail for good
        for (std::uint64_t run = 0; run < 6; ++run) {
            const RunResult a = simulate_one(d, *greedy, run);
            INFO(mode << " mtbf run " << run);
            CHECK((a.status == RunStatus::ok || a.status == RunStatus::failed));
        }
    }
}

TEST_CASE("a lookahead policy decides on stale views of failed robots without harm") {
    auto rollout = rollout_library().create({});
    for (const char* mode : {"chain", "aloha"}) {
        ScenarioDef d = with_keys(default_scenario(), {{"comm", mode},
                                                       {"loss_model", "bernoulli"},
                                                       {"loss_rate", "0.3"},
                                                       {"max_tries", "1"}});
        d.model.segments = 40;
        d.model.robots = 4;
        d.failure.mtbf = 60;
        d.failure.repair = 15;
        for (std::uint64_t run = 0; run < 2; ++run) {
            const RunResult a = simulate_one(d, *rollout, run);
            INFO(mode << " run " << run);
            CHECK((a.status == RunStatus::ok || a.status == RunStatus::failed));
            CHECK(a.failure.failures > 0);
        }
    }
}

TEST_CASE("mtbf = 0 with comm = chain | aloha: the runs of no failure plan at all") {
    auto greedy = greedy_library().create({});
    for (const char* mode : {"chain", "aloha"}) {
        const ScenarioDef d = with_keys(default_scenario(), {{"comm", mode},
                                                             {"loss_model", "bernoulli"},
                                                             {"loss_rate", "0.3"},
                                                             {"hop_delay", "0.1"}});
        REQUIRE_FALSE(d.failure.on());
        for (std::uint64_t run = 0; run < 4; ++run) {
            const RunResult a = simulate_one(d, *greedy, run);  // a plan, off
            Simulation sim(d.info());
            TaskField field;
            field.generate(d.info(), d.seed, run);
            const KernelHost host;
            const RunContext ctx =
                sim.start(field, WithoutPlan(run_setup(d, run, {.host = &host})));
            const RunResult b = sim.run(*greedy, ctx, nullptr);
            CHECK(a.trace_hash == b.trace_hash);
            CHECK(a.comm.messages == b.comm.messages);
            CHECK(a.comm.stale_decisions == b.comm.stale_decisions);
            CHECK(a.failure.failures == 0);
        }
    }
}

TEST_CASE("robots failing and repaired within one slow round: it ends, deterministically") {
    // Rounds last several steps, repairs a fraction of a step: robots fail and come back in
    // the middle of a round (out of the rest of it, they decide in the next).
    auto greedy = greedy_library().create({});
    for (const char* mode : {"chain", "aloha"}) {
        ScenarioDef d = with_keys(default_scenario(), {{"comm", mode},
                                                       {"hop_delay", "0.5"},
                                                       {"delay_dist", "constant"},
                                                       {"slot_time", "0.05"}});
        d.model.segments = 60;
        d.model.robots = 6;
        d.failure.mtbf = 25;
        d.failure.repair = 0.2;
        std::uint64_t failures = 0;
        for (std::uint64_t run = 0; run < 4; ++run) {
            NoDeliveryToAbsent obs;
            const RunResult a = simulate_one(d, *greedy, run, &obs);
            INFO(mode << " run " << run);
            CHECK(a.status == RunStatus::ok);  // repaired: no task is ever lost
            CHECK(a.tasks_done == d.model.segments);
            CHECK(obs.to_absent == 0);
            CHECK(a.comm.messages_delivered + a.comm.messages_lost == a.comm.messages);
            CHECK(a.trace_hash == simulate_one(d, *greedy, run).trace_hash);
            failures += a.failure.failures;
        }
        CHECK(failures > 10);
    }
}
