// Run r gives bit-identical results whatever the thread count or order (Box2D-style
// determinism test: one trace hash per run, compared across worker counts).
#include <catch2/catch.hpp>

#include "core/config/scenario.hpp"
#include "core/runtime/batch_runner.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {
// Pinned: see the test below.
constexpr double kGoldenCompletion = 847.0;
constexpr std::uint64_t kGoldenTrace = 0x2b5785cf9a18f891ULL;

std::vector<JobResult> run_batch(int threads, const std::vector<Job>& jobs) {
    PolicySpec spec;
    spec.library = &greedy_library();
    ScenarioDef a = default_scenario();
    ScenarioDef b = default_scenario();
    b.name = "case2";
    b.model.high_every = 10;
    b.model.robots = 7;
    return run_jobs({a, b}, {spec}, threads, jobs);
}
}  // namespace

TEST_CASE("same seed, same results and trace hashes with 0 (inline), 1 and 2 worker threads") {
    std::vector<Job> jobs;
    for (std::uint64_t r = 0; r < 300; ++r) jobs.push_back(Job{static_cast<int>(r % 2), 0, r / 2});
    const auto inline_ = run_batch(0, jobs);
    const auto one = run_batch(1, jobs);
    const auto two = run_batch(2, jobs);
    REQUIRE(inline_.size() == jobs.size());
    for (std::size_t i = 0; i < jobs.size(); ++i)
        REQUIRE(inline_[i].result.trace_hash == one[i].result.trace_hash);
    REQUIRE(one.size() == jobs.size());
    REQUIRE(two.size() == jobs.size());
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        INFO("job " << i);
        REQUIRE(one[i].job.run_number == jobs[i].run_number);
        REQUIRE(two[i].job.run_number == jobs[i].run_number);
        REQUIRE(one[i].result.trace_hash == two[i].result.trace_hash);
        REQUIRE(one[i].result.completion_steps == two[i].result.completion_steps);
        REQUIRE(one[i].result.wait_steps == two[i].result.wait_steps);
        REQUIRE(one[i].result.events == two[i].result.events);
    }
}

TEST_CASE("run order does not matter: a run alone equals the run inside a batch") {
    std::vector<Job> jobs;
    for (std::uint64_t r = 0; r < 40; ++r) jobs.push_back(Job{0, 0, r});
    const auto batch = run_batch(2, jobs);
    auto greedy = greedy_library().create({});
    for (std::uint64_t r : {39ULL, 7ULL, 0ULL}) {
        const RunResult alone = simulate_one(default_scenario(), *greedy, r);
        CHECK(alone.trace_hash == batch[r].result.trace_hash);
    }
}

TEST_CASE("the event trace of case 1, run 0 is pinned") {
    // Changing the model or the event order changes this value; do it deliberately and
    // update the value here and in docs/model.md together.
    auto greedy = greedy_library().create({});
    const RunResult r = simulate_one(default_scenario(), *greedy, 0);
    CHECK(r.completion_steps == kGoldenCompletion);
    CHECK(r.trace_hash == kGoldenTrace);
}

TEST_CASE("different seeds give different pipelines, same seed the same across policies") {
    ScenarioDef d = default_scenario();
    TaskField a, b;
    a.generate(d.info(), d.seed, 5);
    b.generate(d.info(), d.seed + 1, 5);
    CHECK(a.load != b.load);
    // The field never depends on the policy: it is generated before any decision.
    auto greedy = greedy_library().create({});
    RandomPolicy random;
    const RunResult g = simulate_one(d, *greedy, 5);
    const RunResult x = simulate_one(d, random, 5);
    CHECK(g.total_load == x.total_load);
}
