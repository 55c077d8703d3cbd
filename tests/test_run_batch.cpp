// tests/test_run_batch.cpp — the batch of stored runs (results/run_batch.hpp) that `seqalloc
// run` and seqalloc.run both call: its ranges, the runs it skips, what it runs and stores.
#include <SQLiteCpp/SQLiteCpp.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <vector>

#include "core/config/scenario_io.hpp"
#include "results/run_batch.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using Catch::Matchers::Contains;

namespace {

ScenarioDef small_scenario() {
    ScenarioDef def = default_scenario();
    apply_scenario_key(def, "segments", "30");
    validate(def);
    return def;
}

LoadedPolicy greedy(const ScenarioDef& def) {
    return load_policy(std::make_unique<PolicyLibrary>(PolicyLibrary::open(
                           std::string(SEQALLOC_TEST_PLUGIN_DIR) + "/seqalloc_greedy.so")),
                       PolicyConfig{}, def);
}

std::vector<std::int64_t> stored_run_numbers(const std::string& db) {
    SQLite::Database d(db);
    SQLite::Statement q(d, "SELECT run_number FROM run ORDER BY run_number");
    std::vector<std::int64_t> out;
    while (q.executeStep()) out.push_back(q.getColumn(0).getInt64());
    return out;
}

}  // namespace

TEST_CASE("parse_batch_range: the CLI's runs, first-run and threads, each named when refused") {
    const BatchRange r = parse_batch_range("20", "7", "3");
    REQUIRE(r.runs == 20);
    REQUIRE(r.first == 7);
    REQUIRE(r.threads == 3);
    REQUIRE_THROWS_WITH(parse_batch_range("0", "0", "1"), Contains("runs = 0"));
    REQUIRE_THROWS_WITH(parse_batch_range("2.0", "0", "1"), Contains("runs = 2.0"));
    REQUIRE_THROWS_WITH(parse_batch_range("1", "-1", "1"), Contains("first-run = -1"));
    REQUIRE_THROWS_WITH(parse_batch_range("2", std::to_string(1LL << 62), "1"),
                        Contains("first-run + runs - 1"));
    REQUIRE_THROWS_WITH(parse_batch_range("1", "0", "257"), Contains("threads = 257"));
}

TEST_CASE("missing_run: the i-th run number still to do when the stored ones are skipped") {
    const std::vector<std::uint64_t> stored{2, 3, 5};
    std::vector<std::uint64_t> got;
    for (std::size_t i = 0; i < 4; ++i) got.push_back(missing_run(0, stored, i));
    REQUIRE(got == std::vector<std::uint64_t>{0, 1, 4, 6});
    REQUIRE(missing_run(10, {10}, 0) == 11);
    REQUIRE(missing_run(10, {}, 3) == 13);
}

TEST_CASE("a batch runs what the batch runner runs and tallies it") {
    const ScenarioDef def = small_scenario();
    const LoadedPolicy policy = greedy(def);
    RunBatch batch(def, policy.spec, parse_batch_range("4", "3", "2"), std::nullopt);
    REQUIRE(batch.writer() == nullptr);
    REQUIRE(batch.todo() == 4);
    std::size_t last = 0;
    batch.run([&](std::size_t done) { last = done; });
    REQUIRE(last == 4);
    std::vector<Job> jobs;
    for (std::uint64_t r = 3; r < 7; ++r) jobs.push_back(Job{0, 0, r});
    BatchStats want;
    for (const JobResult& r : test::run_jobs({def}, {policy.spec}, 1, jobs))
        if (r.result.status == RunStatus::ok) want.add(r.result.completion_steps);
    const BatchTally& t = batch.tally();
    REQUIRE(t.by_status[0] + t.not_ok() == 4);
    REQUIRE(t.completion.n == want.n);
    REQUIRE(t.completion.sum == want.sum);
    REQUIRE(t.completion.min == want.min);
    REQUIRE(t.completion.max == want.max);
    REQUIRE(batch.record().policy == "greedy");
    REQUIRE(batch.record().scenario_hash == def.hash());
}

TEST_CASE("a stored batch skips the runs the database holds, unless again") {
    const ScenarioDef def = small_scenario();
    const LoadedPolicy policy = greedy(def);
    const std::string db = test::temp_file("run_batch", "runs.db");
    std::filesystem::remove(db);
    BatchStore store{db, false, std::nullopt, "test_run_batch", ""};
    {
        RunBatch a(def, policy.spec, parse_batch_range("3", "0", "1"), store);
        REQUIRE(a.skipped() == 0);
        REQUIRE_FALSE(std::filesystem::exists(db));  // opened at the first finished run
        a.run();
        REQUIRE(a.writer()->stored() == 3);
        REQUIRE(a.writer()->campaign_id() > 0);
    }
    {
        RunBatch b(def, policy.spec, parse_batch_range("5", "0", "1"), store);
        REQUIRE(b.skipped() == 3);
        REQUIRE(b.todo() == 2);
        b.run();
        REQUIRE(b.writer()->stored() == 2);
    }
    REQUIRE(stored_run_numbers(db) == std::vector<std::int64_t>{0, 1, 2, 3, 4});
    store.again = true;
    {
        RunBatch c(def, policy.spec, parse_batch_range("2", "0", "1"), store);
        REQUIRE(c.skipped() == 0);
        c.run();
    }
    REQUIRE(stored_run_numbers(db) == std::vector<std::int64_t>{0, 0, 1, 1, 2, 3, 4});

    store.again = false;
    store.campaign_name = "";
    const std::string fresh = test::temp_file("run_batch", "never.db");
    std::filesystem::remove(fresh);
    store.db = fresh;
    REQUIRE_THROWS_WITH(RunBatch(def, policy.spec, parse_batch_range("1", "0", "1"), store),
                        Contains("--campaign-name: must not be empty"));
    store.campaign_name.reset();
    store.db = test::temp_file("run_batch", "no_such_folder/x.db");
    REQUIRE_THROWS_WITH(RunBatch(def, policy.spec, parse_batch_range("1", "0", "1"), store),
                        Contains("does not exist"));
    REQUIRE_FALSE(std::filesystem::exists(fresh));
}
