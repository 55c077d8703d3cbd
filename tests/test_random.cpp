// Known values pin the generators and distributions: a change to any of them changes
// every task field, so it must be deliberate (and these values updated with it).
#include <catch2/catch.hpp>
#include <cmath>
#include <seqalloc/random.hpp>

#include "core/base/streams.hpp"
#include "core/config/scenario.hpp"
#include "core/kernel/policy_streams.hpp"
#include "core/kernel/simulation.hpp"
#include "core/kernel/task_field.hpp"

using namespace seqalloc;

TEST_CASE("SplitMix64 matches the published reference output") {
    std::uint64_t s = 0;
    REQUIRE(splitmix64(s) == 0xe220a8397b1dcdafULL);  // Vigna's reference, seed 0
}

TEST_CASE("xoshiro256** matches the reference algorithm") {
    // Reference: state {1,2,3,4}: first output rotl(2*5, 7)*9 = 11520, then 0.
    Rng r = Rng::from_state(1, 2, 3, 4);
    REQUIRE(r.next_u64() == 11520ULL);
    REQUIRE(r.next_u64() == 0ULL);
    REQUIRE(r.next_u64() == 1509978240ULL);
    REQUIRE(r.next_u64() == 1215971899390074240ULL);
}

TEST_CASE("seeded streams and the Gaussian are pinned") {
    Rng r(42);
    CHECK(r.next_u64() == 0x15780b2e0c2ec716ULL);
    CHECK(r.next_u64() == 0x6104d9866d113a7eULL);
    Rng n(7);
    CHECK(n.normal() == 0.96436185272551844);
    CHECK(n.normal() == -1.0637531974798475);
    CHECK(n.normal() == -0.30393012386565671);
    CHECK(stream(1, 0, Purpose::task_load).next_u64() == 0xe6d1c194e951e1faULL);
}

TEST_CASE("streams differ per run and per purpose") {
    const auto a = stream(1, 0, Purpose::task_load).next_u64();
    CHECK(a != stream(1, 1, Purpose::task_load).next_u64());
    CHECK(a != stream(1, 0, Purpose::leak).next_u64());
    CHECK(a != stream(2, 0, Purpose::task_load).next_u64());
}

TEST_CASE("the streams a policy receives are pinned and one-way (SHA-256), the world's unchanged") {
    // References: Python's hashlib.sha256(b"seqalloc policy stream v2\0" + struct.pack("<QQ",
    // seed, run)) as struct.unpack("<4Q", ...): policy, rollout, partition, training.
    CHECK(policy_stream_key(1, 0, Purpose::policy) == 0x2709390f9bc4ad5eULL);
    CHECK(policy_stream_key(1, 0, Purpose::rollout) == 0x0a81252cbac4263fULL);
    CHECK(policy_stream_key(1, 0, Purpose::partition) == 0xd385e8991a34cc81ULL);
    CHECK(policy_stream_key(1, 0, Purpose::training) == 0x12db584db5dc93f5ULL);
    CHECK(policy_stream_key(2, 5, Purpose::policy) == 0x3019c71ab75d9d33ULL);
    CHECK(policy_stream_key(2, 5, Purpose::training) == 0x0a56e619ccdccd83ULL);
    CHECK(policy_stream_key(1, 0, Purpose::policy) == 0x2709390f9bc4ad5eULL);  // after another
    CHECK_THROWS(policy_stream_key(1, 0, Purpose::task_load));
    CHECK(policy_stream(1, 0, Purpose::policy).next_u64() == 0x42ba301396c73a5fULL);
    CHECK(kStreamLayout == 2);
    // What run_context hands a policy: these streams, none of the world's derivation.
    const ScenarioDef def = default_scenario();
    Simulation sim(def.info());
    RunContext ctx = run_context(sim, 1, 0, nullptr);
    CHECK(ctx.rng.next_u64() == 0x42ba301396c73a5fULL);
    CHECK(ctx.sampling_rng.next_u64() == policy_stream(1, 0, Purpose::rollout).next_u64());
    CHECK(policy_stream(1, 0, Purpose::policy).next_u64() !=
          stream(1, 0, Purpose::policy).next_u64());
}

TEST_CASE("uniform, below and normal have the right moments") {
    Rng r(123);
    const int n = 400000;
    double su = 0, sn = 0, sn2 = 0, sn3 = 0;
    int counts[6] = {0};
    for (int i = 0; i < n; ++i) {
        const double u = r.uniform();
        REQUIRE(u >= 0.0);
        REQUIRE(u < 1.0);
        su += u;
        const double z = r.normal();
        sn += z;
        sn2 += z * z;
        sn3 += z * z * z;
        ++counts[r.below(6)];
    }
    CHECK(su / n == Approx(0.5).margin(0.003));
    CHECK(sn / n == Approx(0.0).margin(0.006));
    CHECK(sn2 / n == Approx(1.0).margin(0.01));
    CHECK(sn3 / n == Approx(0.0).margin(0.02));
    for (int c : counts) CHECK(c / double(n) == Approx(1.0 / 6).margin(0.004));
}

TEST_CASE("task field of run r is pinned and depends only on (seed, r)") {
    const ScenarioInfo info = default_scenario().info();
    TaskField f, g;
    f.generate(info, 1, 0);
    const int expected[10] = {1, 2, 2, 3, 26, 2, 2, 2, 2, 21};
    for (int i = 0; i < 10; ++i) CHECK(f.load[static_cast<std::size_t>(i + 1)] == expected[i]);
    CHECK(f.total() == 2072);
    g.generate(info, 1, 0);
    CHECK(f.load == g.load);
    g.generate(info, 1, 1);
    CHECK(f.load != g.load);
}

TEST_CASE("loads are rounded Gaussians, at least 1, and leaks occur at rate p_lek") {
    ScenarioInfo info = default_scenario().info();
    info.segments = 200000;
    info.p_leak = 0.05;
    TaskField f;
    f.generate(info, 9, 3);
    long leaks = 0;
    double high_sum = 0;
    long high_n = 0;
    for (int s = 1; s <= info.segments; ++s) {
        REQUIRE(f.load[static_cast<std::size_t>(s)] >= 1);
        leaks += f.leak[static_cast<std::size_t>(s)];
        if (!f.leak[static_cast<std::size_t>(s)] && info.is_high(s)) {
            high_sum += f.load[static_cast<std::size_t>(s)];
            ++high_n;
        }
    }
    CHECK(leaks / double(info.segments) == Approx(0.05).margin(0.003));
    CHECK(high_sum / high_n == Approx(25.0).margin(0.1));  // rounding half up is unbiased here
}
