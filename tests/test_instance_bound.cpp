// The per-run proven bound (docs/model.md, "A bound for every run"): its parts by hand, and no
// completion time of any policy below it on tens of thousands of random small pipelines.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/runtime/batch_runner.hpp"
#include "dqn_helpers.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

ScenarioInfo line(int segments, int robots, int reach, int move_steps = 1) {
    ScenarioInfo s;
    s.segments = segments;
    s.robots = robots;
    s.reach = reach;
    s.move_steps = move_steps;
    return s;
}

InstanceBound bound(const ScenarioInfo& s, std::vector<std::int32_t> loads) {
    loads.insert(loads.begin(), 0);  // index 0: segment 0 holds no task
    return instance_bound(s, loads);
}

// A random small scenario: 2-6 robots, k 1-4, 2-30 segments, n_l 1-3, loads of every shape.
ScenarioDef random_scenario(Rng& rng) {
    ScenarioDef d = default_scenario();
    d.model.robots = 2 + static_cast<int>(rng.below(5));
    d.model.segments = 2 + static_cast<int>(rng.below(29));
    d.comm_range = d.segment_length * static_cast<double>(1 + rng.below(4));
    d.model.move_steps = 1 + static_cast<int>(rng.below(3));
    d.model.high_every = 1 + static_cast<int>(rng.below(6));
    d.model.mu_low = static_cast<double>(rng.below(6));
    d.model.mu_high = static_cast<double>(1 + rng.below(40));
    d.model.mu_leak = static_cast<double>(rng.below(60));
    d.model.p_leak = 0.3 * rng.uniform();
    d.model.alpha = 0.6 * rng.uniform();
    d.seed = rng.below(1000);
    return d;
}

// A DQN model with random weights for reach k (its choices are arbitrary, which is the point).
std::string random_dqn_model(int k) {
    return write_random_model(temp_file("instance", "random_k" + std::to_string(k) + ".dqn"),
                              100 + static_cast<std::uint64_t>(k), k, {32, 32});
}

PolicyPtr dqn_policy(int k) {
    static const PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_DQN_PLUGIN);
    static std::array<std::string, 5> models;
    if (models[static_cast<std::size_t>(k)].empty())
        models[static_cast<std::size_t>(k)] = random_dqn_model(k);
    return lib.create(opts({{"model", models[static_cast<std::size_t>(k)]}}));
}

// Which part of the bound is the largest, counted over a sample.
struct Tally {
    int runs = 0, ok = 0, at_bound = 0, work = 0, chain = 0, split = 0;
    double worst = 1e300;  // smallest completion - bound seen

    void add(const RunResult& r, const InstanceBound& b) {
        ++runs;
        if (r.status != RunStatus::ok) return;
        ++ok;
        worst = std::min(worst, r.completion_steps - b.value);
        if (r.completion_steps <= b.value + 1e-9) ++at_bound;
        if (b.value == b.work) ++work;
        if (b.value > b.work && b.value == b.chain) ++chain;
        if (b.value > b.work && b.value > b.chain) ++split;
    }
};

// `runs` random pipelines run by `make_policy`'s policy; every ok run checked against its bound.
template <class MakePolicy>
Tally check_policy(int runs, std::uint64_t seed, comm::CommMode mode, MakePolicy make_policy) {
    Rng rng(seed);
    Tally t;
    for (int i = 0; i < runs; ++i) {
        ScenarioDef d = random_scenario(rng);
        d.comm.mode = mode;
        const ScenarioInfo info = d.info();
        TaskField field;
        field.generate(info, d.seed, static_cast<std::uint64_t>(i));
        PolicyPtr policy = make_policy(info);
        Simulation sim(info);
        const KernelHost host;
        const RunContext ctx =
            sim.start(field, run_setup(d, static_cast<std::uint64_t>(i), {.host = &host}));
        const RunResult r = sim.run(*policy, ctx);
        const InstanceBound b = instance_bound(info, field.load);
        if (r.status == RunStatus::ok && r.completion_steps < b.value - 1e-9)
            FAIL("run " << i << " completes at " << r.completion_steps << " below its bound "
                        << b.value << " (work " << b.work << ", chain " << b.chain << ", split "
                        << b.split << "), " << info.segments << " segments, " << info.robots
                        << " robots, k " << info.reach << ", n_l " << info.move_steps);
        t.add(r, b);
    }
    return t;
}

// Runs per policy: 10,000 in the Release suite; a fifth under the sanitizers, which check
// memory there, not the bound.
int sample(int release) {
#if defined(__SANITIZE_ADDRESS__)
    return release / 5;
#else
    return release;
#endif
}

}  // namespace

TEST_CASE("the instance bound's parts by hand") {
    // docs/model.md's worked example: 2 robots, k = 1, loads 9, 1, 1; greedy completes at 12.
    const InstanceBound ex = bound(line(3, 2, 1), {9, 1, 1});
    CHECK(ex.work == 3 + 9);  // n_s n_l + the largest task
    // The chain: tasks 1 and 3 are more than (n_r - 1) k = 1 apart, so task 3 starts after task
    // 1 ends and a hop: 1 + 9 + 1 + 1 = 12.
    CHECK(ex.chain == 12);
    CHECK(ex.value == 12);

    // Work: the mean rounded up (11 / 2 -> 6) against the pair of the 2nd and 3rd largest.
    CHECK(bound(line(3, 2, 5), {4, 4, 3}).work == 3 + 7);        // 4 + 3: two tasks share a robot
    CHECK(bound(line(4, 3, 5), {1, 1, 1, 1}).work == 4 + 2);     // ceil(4 / 3) = 2 = 1 + 1
    CHECK(bound(line(5, 2, 5), {3, 3, 3, 3, 3}).work == 5 + 9);  // ceil(15 / 2) = 8 < 3+3+3
    CHECK(bound(line(2, 2, 1, 3), {5, 1}).work == 6 + 5);        // n_l = 3

    // The chain with 2 robots, k = 1: tasks 1, 3, 5 of load 10 are sequential, each the hop
    // count after the previous one's end minus (n_r - 1) k: 1 + 10 + (1 + 10) + (1 + 10) = 33,
    // then 0 segments to walk; the work part says 5 + 20 (two of the three 10s share a robot).
    const InstanceBound c = bound(line(5, 2, 1), {10, 1, 10, 1, 10});
    CHECK(c.work == 5 + 20);
    CHECK(c.chain == 33);
    CHECK(c.value == 33);

    // The split: task 1 (load 20) ends at 21 at the earliest; the robots then stand on segments
    // <= 1 and <= 2 and walk 9 + 8 = 17 segments, and the work past segment 1 + D = 2 (8 tasks of
    // load 6) is all still to do: 21 + (17 + 48) / 2 = 53.5, above the work part 10 + 35 = 45
    // and the best chain (tasks 1, 3, 5, 7, 9 or 10: 50).
    std::vector<std::int32_t> s = {20, 1, 6, 6, 6, 6, 6, 6, 6, 6};
    const InstanceBound sp = bound(line(10, 2, 1), s);
    CHECK(sp.split == Approx(21 + (9 + 8 + 48) / 2.0));
    CHECK(sp.work == 10 + 35);
    CHECK(sp.value == sp.split);
    CHECK(sp.chain == 50);
}

TEST_CASE("the instance bound never decreases when a load grows") {
    Rng rng(7);
    for (int trial = 0; trial < 2000; ++trial) {
        const int n = 1 + static_cast<int>(rng.below(25));
        const ScenarioInfo s =
            line(n, 2 + static_cast<int>(rng.below(4)), 1 + static_cast<int>(rng.below(4)),
                 1 + static_cast<int>(rng.below(2)));
        std::vector<std::int32_t> loads(static_cast<std::size_t>(n));
        for (auto& m : loads) m = 1 + static_cast<std::int32_t>(rng.below(30));
        const double before = bound(s, loads).value;
        loads[rng.below(static_cast<std::uint64_t>(n))] +=
            1 + static_cast<std::int32_t>(rng.below(9));
        CHECK(bound(s, loads).value >= before);
    }
}

TEST_CASE("no policy completes below the instance bound (10,000 random runs each)") {
    // Every shipped policy and a random one, on random pipelines of 2-30 segments; greedy also
    // under the chain protocol. The bound must hold for any schedule, so for each of them.
    const Tally greedy =
        check_policy(sample(10000), 1, comm::CommMode::ideal,
                     [](const ScenarioInfo&) { return greedy_library().create({}); });
    const Tally random =
        check_policy(sample(10000), 2, comm::CommMode::ideal, [](const ScenarioInfo&) {
            // Made here, so destroyed here (a PolicyPtr's deleter is the plugin's).
            return PolicyPtr(new RandomPolicy(), PolicyDeleter{[](Policy* p) { delete p; }});
        });
    const Tally dqn = check_policy(sample(10000), 3, comm::CommMode::ideal,
                                   [](const ScenarioInfo& info) { return dqn_policy(info.reach); });
    const Tally rollout =
        check_policy(sample(10000), 4, comm::CommMode::ideal, [](const ScenarioInfo&) {
            return rollout_library().create(opts({{"samples", "1"}}));
        });
    const Tally chain =
        check_policy(sample(2000), 5, comm::CommMode::chain,
                     [](const ScenarioInfo&) { return greedy_library().create({}); });
    for (const Tally* t : {&greedy, &random, &dqn, &rollout, &chain}) {
        INFO("ok " << t->ok << " of " << t->runs << ", at the bound " << t->at_bound
                   << ", work/chain/split largest " << t->work << "/" << t->chain << "/" << t->split
                   << ", least margin " << t->worst);
        CHECK(t->ok >= t->runs * 9 / 10);  // the sample is made of finished runs
        CHECK(t->worst >= -1e-9);
    }
    // The sample exercises every part of the bound, and greedy often meets it (the bound is
    // then the optimum), so the test could catch a bound that is a step too high.
    CHECK(greedy.at_bound > sample(100));
    CHECK(greedy.work > sample(100));
    CHECK(greedy.chain > sample(100));
    CHECK(greedy.split > sample(10));
    WARN("greedy at the bound in " << greedy.at_bound << " of " << greedy.ok << " runs; parts "
                                   << greedy.work << "/" << greedy.chain << "/" << greedy.split);
}
