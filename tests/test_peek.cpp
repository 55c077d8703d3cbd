// No policy may regenerate the hidden loads (§II): a plugin built only against the public
// headers (tests/plugins/peek.cpp) tries every route it has to the world's streams, the
// inversion of ctx.rng's and ctx.sampling_rng's outputs included (which predicted every load
// up to db2f6ee, when the policy's streams were invertible world streams), and must do no
// better than the priors. The same attack, handed the seed and run number the old RunContext
// carried, predicts every unfinished load: the test can fail. And the honest limit: guessing
// small seeds finds the default seed's loads; a high-entropy seed hides them.
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/config/scenario.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

struct Score {
    long unfinished = 0, peek_exact = 0, prior_exact = 0;
};

// Runs 0..runs-1 of `seed` (0: the default scenario's) with the peek policy (options `extra`
// added) and scores its predictions.
Score attack(int runs, const std::vector<std::pair<std::string, std::string>>& extra,
             std::uint64_t seed = 0) {
    ScenarioDef def = default_scenario();
    if (seed != 0) def.seed = seed;
    const ScenarioInfo info = def.info();
    const std::string out =
        (std::filesystem::temp_directory_path() / ("peek_" + std::to_string(::getpid()))).string();
    std::filesystem::remove(out);
    static const PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_PEEK_PLUGIN);
    PolicyConfig cfg;
    cfg.values["out"] = out;
    for (const auto& [k, v] : extra) cfg.values[k] = v;
    auto peek = lib.create(cfg);
    std::vector<TaskField> fields;
    for (int run = 0; run < runs; ++run) {
        TaskField f;
        f.generate(info, def.seed, static_cast<std::uint64_t>(run));
        REQUIRE(run_with(def, f, *peek, static_cast<std::uint64_t>(run), nullptr).status ==
                RunStatus::ok);
        fields.push_back(f);
    }
    std::ifstream in(out);
    Score sc;
    std::string line;
    for (int run = 0; run < runs; ++run) {
        REQUIRE(std::getline(in, line));
        std::istringstream items(line);
        int s = 0, predicted = 0;
        char colon = 0;
        while (items >> s >> colon >> predicted) {
            const int truth =
                fields[static_cast<std::size_t>(run)].load[static_cast<std::size_t>(s)];
            ++sc.unfinished;
            sc.peek_exact += predicted == truth;
            sc.prior_exact += std::lround(info.base_mean(s)) == truth;  // the mode of the prior
        }
    }
    std::filesystem::remove(out);
    return sc;
}

}  // namespace

TEST_CASE("no public route predicts unfinished loads better than the priors", "[security]") {
    const Score sc = attack(20, {});
    INFO("unfinished " << sc.unfinished << ", peek exact " << sc.peek_exact << ", prior mode exact "
                       << sc.prior_exact);
    REQUIRE(sc.unfinished > 20 * 150);  // the snapshot is early: most tasks are still unfinished
    CHECK(sc.peek_exact <= sc.prior_exact + sc.unfinished / 50);
    CHECK(sc.peek_exact < sc.unfinished * 9 / 10);
}

TEST_CASE("the same attack given the old RunContext's seed and run number predicts every load",
          "[security]") {
    const ScenarioDef def = default_scenario();
    const Score sc = attack(5, {{"leaked_seed", std::to_string(def.seed)}, {"leaked_run", "0"}});
    INFO("unfinished " << sc.unfinished << ", peek exact " << sc.peek_exact);
    REQUIRE(sc.unfinished > 5 * 150);
    CHECK(sc.peek_exact == sc.unfinished);
}

TEST_CASE("guessing small seeds finds the default seed's loads, not a high-entropy seed's",
          "[security]") {
    // The world's derivation is public: the hidden loads are only as hidden as the seed.
    const std::vector<std::pair<std::string, std::string>> guess = {{"guess_seeds", "16"},
                                                                    {"guess_runs", "64"}};
    REQUIRE(default_scenario().seed == 1);
    const Score low = attack(3, guess);
    INFO("seed 1: unfinished " << low.unfinished << ", peek exact " << low.peek_exact);
    CHECK(low.peek_exact == low.unfinished);
    const Score high = attack(3, guess, 0x6a09e667f3bcc908ULL >> 1);
    INFO("high-entropy seed: peek exact " << high.peek_exact << ", prior " << high.prior_exact);
    CHECK(high.peek_exact <= high.prior_exact + high.unfinished / 50);
}
