// The protocol layer in the kernel (§V-B, Figs. 3, 6): decisions on what arrived.
#include <catch2/catch.hpp>

#include "core/config/scenario.hpp"
#include "core/config/scenario_io.hpp"
#include "core/runtime/batch_runner.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {
ScenarioDef with_comm(ScenarioDef d,
                      std::initializer_list<std::pair<const char*, const char*>> keys) {
    for (const auto& [k, v] : keys) set_scenario_key(d, k, v);
    validate(d);
    return d;
}
}  // namespace

TEST_CASE("zero loss and zero delay give exactly the ideal run (same trace hash)") {
    auto greedy = greedy_library().create({});
    RandomPolicy random;
    for (const char* mode : {"chain", "aloha"}) {
        for (int robots : {2, 5, 9}) {
            ScenarioDef ideal = default_scenario();
            ideal.model.segments = 80;
            ideal.model.robots = robots;
            const ScenarioDef proto = with_comm(ideal, {{"comm", mode}});
            for (std::uint64_t run = 0; run < 6; ++run) {
                Policy& p = run % 2 ? static_cast<Policy&>(random) : *greedy;
                const RunResult a = simulate_one(ideal, p, run);
                const RunResult b = simulate_one(proto, p, run);
                INFO(mode << " robots " << robots << " run " << run);
                REQUIRE(b.status == RunStatus::ok);
                CHECK(a.trace_hash == b.trace_hash);
                CHECK(a.completion_steps == b.completion_steps);
                CHECK(b.comm.rounds > 0);
                CHECK(b.comm.messages > 0);
                CHECK(b.comm.messages_lost == 0);
                CHECK(b.comm.stale_decisions == 0);
                CHECK(b.comm.protocol_wait_steps == 0.0);
            }
        }
    }
}

TEST_CASE("chain mode with zero loss and delay traces like ideal mode for a lookahead policy too") {
    // The rollout builds sandboxes from the Observation: in chain mode every robot holds
    // the whole state, so its Observation (and its choices) equal the ideal ones.
    auto policy = rollout_library().create({});
    ScenarioDef ideal = default_scenario();
    ideal.model.segments = 60;
    const ScenarioDef chain = with_comm(ideal, {{"comm", "chain"}});
    for (std::uint64_t run = 0; run < 3; ++run) {
        const RunResult a = simulate_one(ideal, *policy, run);
        const RunResult b = simulate_one(chain, *policy, run);
        CHECK(a.trace_hash == b.trace_hash);
        CHECK(a.completion_steps == b.completion_steps);
    }
}

TEST_CASE("heavy loss and delay: connectivity holds, no task is done twice, every run ends") {
    Rng pick(77);
    auto greedy = greedy_library().create({});
    RandomPolicy random;
    std::uint64_t lost = 0, stale = 0, estimated = 0;
    for (int run = 0; run < 60; ++run) {
        ScenarioDef d = default_scenario();
        d.model.segments = 20 + static_cast<int>(pick.below(80));
        const int k = 1 + static_cast<int>(pick.below(4));
        d.comm_range = 3.0 * k;
        d.model.robots = 2 + static_cast<int>(pick.below(8));
        d.seed = pick.next_u64() >> 1;
        const bool aloha = run % 4 == 3;
        const std::string loss = std::to_string(0.2 + 0.5 * pick.uniform());
        const ScenarioDef p = with_comm(d, {{"comm", aloha ? "aloha" : "chain"},
                                            {"loss_model", run % 2 ? "gilbert" : "bernoulli"},
                                            {"loss_rate", loss.c_str()},
                                            {"hop_delay", "0.2"},
                                            {"max_tries", "2"}});
        InvariantChecker chk;
        Policy& pol = run % 3 == 0 ? static_cast<Policy&>(random) : *greedy;
        const RunResult r = simulate_one(p, pol, static_cast<std::uint64_t>(run), &chk);
        INFO("run " << run << " robots " << d.model.robots << " k " << k << " loss " << loss);
        REQUIRE(r.status == RunStatus::ok);
        REQUIRE(r.tasks_done == d.model.segments);
        lost += r.comm.messages_lost;
        stale += r.comm.stale_decisions;
        estimated += r.comm.estimated_actions;
    }
    CHECK(lost > 0);
    CHECK(stale > 0);
    CHECK(estimated > 0);  // missing actions of earlier robots were estimated with the policy
}

TEST_CASE("delays make robots wait for the protocol, and that waiting is counted") {
    auto greedy = greedy_library().create({});
    const ScenarioDef ideal = default_scenario();
    const ScenarioDef slow =
        with_comm(ideal, {{"comm", "chain"}, {"hop_delay", "0.25"}, {"delay_dist", "constant"}});
    double ideal_sum = 0, slow_sum = 0;
    for (std::uint64_t run = 0; run < 10; ++run) {
        const RunResult a = simulate_one(ideal, *greedy, run);
        const RunResult b = simulate_one(slow, *greedy, run);
        CHECK(b.comm.protocol_wait_steps > 0);
        CHECK(b.comm.latency_mean_steps > 0);
        CHECK(b.comm.latency_p95_steps >= b.comm.latency_mean_steps * 0.5);
        ideal_sum += a.completion_steps;
        slow_sum += b.completion_steps;
    }
    CHECK(slow_sum > ideal_sum);
}

TEST_CASE("communication keys are scenario keys with checked ranges") {
    ScenarioDef d = default_scenario();
    CHECK_THROWS_AS(set_scenario_key(d, "comm", "smoke-signals"), InputError);
    set_scenario_key(d, "loss_rate", "1.5");
    CHECK_THROWS_AS(validate(d), InputError);
    ScenarioDef ideal = default_scenario();
    ScenarioDef chain = with_comm(ideal, {{"comm", "chain"}});
    CHECK(ideal.hash() != chain.hash());
    CHECK(chain.params().size() > ideal.params().size());
}

TEST_CASE("a copied simulation goes on with its own copy of the protocol rounds") {
    // Copying clones the rounds (channel streams, what every robot knows, the round under
    // way): the copy and the original end alike, and unlike the same run in ideal mode.
    auto greedy = greedy_library().create({});
    const ScenarioDef d = with_comm(default_scenario(), {{"comm", "chain"},
                                                         {"loss_model", "bernoulli"},
                                                         {"loss_rate", "0.3"},
                                                         {"hop_delay", "0.2"}});
    const ScenarioInfo info = d.info();
    TaskField field;
    field.generate(info, d.seed, 4);
    const KernelHost host;
    Simulation sim(info);
    const RunContext ctx = sim.start(field, run_setup(d, 4, {.host = &host}));
    greedy->begin_run(ctx);
    REQUIRE(sim.advance(*greedy, 200 * kTicksPerStep + 1));
    Simulation copy = sim;
    const RunResult a = sim.run(*greedy, ctx);
    const RunResult b = copy.run(*greedy, ctx);
    CHECK(a.trace_hash == b.trace_hash);
    CHECK(a.comm.messages == b.comm.messages);
    CHECK(a.comm.stale_decisions == b.comm.stale_decisions);
    CHECK(a.comm.stale_decisions > 0);
    CHECK(a.trace_hash == simulate_one(d, *greedy, 4).trace_hash);  // as if never paused or copied
    ScenarioDef ideal = d;
    ideal.comm = comm::CommConfig{};
    CHECK(simulate_one(ideal, *greedy, 4).trace_hash != a.trace_hash);
}
