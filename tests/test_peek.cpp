// No policy may regenerate the hidden loads (§II): a plugin built only against the public
// headers (tests/plugins/peek.cpp) tries every route it has to the world's streams and must
// do no better than the priors. The same attack, handed the seed and run number the old
// RunContext carried, predicts every unfinished load: the test can fail.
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

// Runs 0..runs-1 with the peek policy (options `extra` added) and scores its predictions.
Score attack(int runs, const std::vector<std::pair<std::string, std::string>>& extra) {
    const ScenarioDef def = default_scenario();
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
        REQUIRE(
            run_with(info, f, *peek, def.seed, static_cast<std::uint64_t>(run), nullptr).status ==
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
