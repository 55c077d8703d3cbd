// The rollout policy (plugins/rollout, docs/rollout.md): never worse than its base when the
// lookahead is exact, blind to hidden loads, deterministic whatever the thread count.
#include <catch2/catch.hpp>
#include <string>

#include "core/config/scenario.hpp"
#include "core/runtime/batch_runner.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {}  // namespace

TEST_CASE(
    "options: bad values are refused, unknown ones go to the base policy and are checked there") {
    CHECK_THROWS(rollout_library().create(opts({{"score", "fast"}})));
    CHECK_THROWS(rollout_library().create(opts({{"candidates", "0"}})));
    CHECK_THROWS(rollout_library().create(opts({{"gamma", "1.5"}})));
    CHECK_THROWS(rollout_library().create(opts({{"preset", "nope"}})));
    CHECK_THROWS(rollout_library().create(opts({{"base", "rollout"}})));
    // The base is loaded at begin_run through the host: a missing base fails there.
    auto bad = rollout_library().create(opts({{"base", "no_such_policy"}}));
    CHECK_THROWS(simulate_one(default_scenario(), *bad, 0));
    // greedy declares no options: a key neither the rollout nor its base declares is refused.
    CHECK_THROWS_AS(rollout_library().create(opts({{"horizon", "2"}, {"whatever", "1"}})),
                    InputError);
    CHECK_THROWS_AS(rollout_library().create(opts({{"base.whatever", "1"}})), InputError);
    auto ok = rollout_library().create(opts({{"horizon", "2"}}));
    ScenarioDef d = default_scenario();
    d.model.segments = 40;
    CHECK(simulate_one(d, *ok, 0).status == RunStatus::ok);
}

TEST_CASE("with an exact model and completion scoring the rollout is never worse than greedy") {
    auto greedy = greedy_library().create({});
    auto roll = rollout_library().create(opts({{"score", "completion"}}));
    int better = 0, runs = 0;
    double sum_base = 0, sum_roll = 0;
    for (int robots : {2, 3, 5}) {
        for (int high_every : {3, 5}) {
            ScenarioDef d = default_scenario();
            d.model.segments = 45;
            d.model.alpha = 0;
            d.model.p_leak = 0;
            d.model.robots = robots;
            d.model.high_every = high_every;
            for (std::uint64_t run = 0; run < 12; ++run) {
                const RunResult b = simulate_one(d, *greedy, run);
                const RunResult r = simulate_one(d, *roll, run);
                INFO("robots " << robots << " l_sens " << high_every << " run " << run);
                REQUIRE(b.status == RunStatus::ok);
                REQUIRE(r.status == RunStatus::ok);
                REQUIRE(r.completion_steps <= b.completion_steps);
                better += r.completion_steps < b.completion_steps;
                sum_base += b.completion_steps;
                sum_roll += r.completion_steps;
                ++runs;
            }
        }
    }
    WARN("rollout better than greedy on " << better << "/" << runs << " runs; mean "
                                          << sum_roll / runs << " vs " << sum_base / runs);
    CHECK(better > 0);  // the candidates do matter
}

TEST_CASE("the same holds with several samples (all equal under an exact model) and a wider list") {
    auto greedy = greedy_library().create({});
    auto roll = rollout_library().create(
        opts({{"score", "completion"}, {"samples", "2"}, {"candidates", "6"}}));
    ScenarioDef d = default_scenario();
    d.model.segments = 35;
    d.model.alpha = 0;
    d.model.p_leak = 0;
    d.model.robots = 4;
    for (std::uint64_t run = 0; run < 8; ++run) {
        const RunResult b = simulate_one(d, *greedy, run);
        const RunResult r = simulate_one(d, *roll, run);
        INFO("run " << run);
        REQUIRE(r.completion_steps <= b.completion_steps);
    }
}

TEST_CASE("the rollout never reads hidden loads: choices match until a changed task completes") {
    for (const char* score : {"reward", "completion"}) {
        ScenarioDef d = default_scenario();
        d.model.segments = 80;
        const ScenarioInfo info = d.info();
        const int from = 20;  // loads of segments >= from differ between the two truths
        for (std::uint64_t run : {0ULL, 1ULL, 2ULL}) {
            TaskField a, b;
            a.generate(info, d.seed, run);
            b = a;
            for (int s = from; s <= info.segments; ++s)
                b.load[static_cast<std::size_t>(s)] += 1 + (s * 7) % 13;
            auto pa = rollout_library().create(opts({{"score", score}, {"samples", "2"}}));
            auto pb = rollout_library().create(opts({{"score", score}, {"samples", "2"}}));
            DecisionLog la(from), lb(from);
            const RunResult ra = run_with(d, a, *pa, run, &la);
            const RunResult rb = run_with(d, b, *pb, run, &lb);
            REQUIRE(ra.status == RunStatus::ok);
            REQUIRE(rb.status == RunStatus::ok);
            REQUIRE(la.first_changed > 0);
            REQUIRE(lb.first_changed > 0);
            const Tick until = std::min(la.first_changed, lb.first_changed);
            const auto pre_a = la.before(until), pre_b = lb.before(until);
            INFO("score " << score << " run " << run << ": " << pre_a.size()
                          << " decisions before t = " << until);
            REQUIRE(pre_a.size() > 20);  // a long common prefix: the test is not vacuous
            REQUIRE(pre_a == pre_b);
            CHECK(ra.trace_hash != rb.trace_hash);  // the truths do differ later
        }
    }
}

TEST_CASE("the rollout is deterministic across thread counts and equals a run alone") {
    PolicySpec spec;
    spec.library = &rollout_library();
    spec.config = opts({{"samples", "2"}});
    ScenarioDef a = default_scenario();
    a.model.segments = 90;
    ScenarioDef b = a;
    b.name = "case4-ish";
    b.model.alpha = 0.02;
    b.model.robots = 6;
    std::vector<Job> jobs;
    for (std::uint64_t r = 0; r < 12; ++r) jobs.push_back(Job{static_cast<int>(r % 2), 0, r / 2});
    const auto one = same_across_threads({a, b}, spec, jobs);
    auto alone = rollout_library().create(spec.config);
    const RunResult r3 = simulate_one(a, *alone, 3);
    CHECK(r3.trace_hash == one[6].result.trace_hash);  // job 6 = scenario a, run 3
}

TEST_CASE("one run's decisions spread over 1, 2 or 3 threads give the same run") {
    ScenarioDef d = default_scenario();
    d.model.segments = 80;
    const ScenarioInfo info = d.info();
    TaskField field;
    field.generate(info, d.seed, 1);
    std::vector<std::uint64_t> hashes;
    // hashes[((threads - 1) * 2 + batch) * 2 + score]: one run whatever the threads and batch.
    for (int threads : {1, 2, 3}) {
        const KernelHost host(threads);
        REQUIRE(host.threads() == threads);
        for (const char* batch : {"0", "1"})
            for (const char* score : {"reward", "completion"}) {
                auto p = rollout_library().create(opts(
                    {{"horizon", "32"}, {"samples", "3"}, {"score", score}, {"batch", batch}}));
                Simulation sim(info);
                const RunContext ctx = sim.start(field, run_setup(d, 1, {.host = &host}));
                const RunResult r = sim.run(*p, ctx);
                REQUIRE(r.status == RunStatus::ok);
                hashes.push_back(r.trace_hash);
            }
    }
    REQUIRE(hashes.size() == 12);
    CHECK(hashes[0] != hashes[1]);  // the two scores choose differently here
    for (std::size_t i = 2; i < hashes.size(); ++i) {
        INFO("variant " << i);
        CHECK(hashes[i] == hashes[i % 2]);
    }
    // Through the batch runner: one job with --threads 2 gives its decisions both threads.
    PolicySpec spec;
    spec.library = &rollout_library();
    spec.config = opts({{"samples", "2"}, {"horizon", "16"}});
    const std::vector<Job> one_job = {Job{0, 0, 4}};
    const auto t1 = run_jobs({d}, {spec}, 1, one_job);
    const auto t2 = run_jobs({d}, {spec}, 2, one_job);
    REQUIRE(t1.size() == 1);
    REQUIRE(t2.size() == 1);
    CHECK(t1[0].result.trace_hash == t2[0].result.trace_hash);
}
