// tests/test_run_rows.cpp — app/run_rows: the report's one table of the `run` columns matches
// every schema version, and the reader fills the member of each column it names (in any order,
// with extras by name), qualifying setup's columns over the tables of version 3 on. With it the
// other pieces the report's sections share: report_cell, policy_rank, set_paired, and how a
// database error met opening an input becomes bad input or stays a database error.
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "app/moments.hpp"
#include "app/report_text.hpp"
#include "app/run_rows.hpp"
#include "core/base/key_table.hpp"
#include "results/db_files.hpp"
#include "results/merge.hpp"

using namespace seqalloc::cli;

namespace {

std::string slurp(const std::string& path) {
    std::ifstream f(path);
    REQUIRE(f);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

SQLite::Database memory() {
    return SQLite::Database(":memory:", SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
}

// "name type, name type, ..." of the first `n` columns of `table` (PRAGMA table_info).
std::string columns_of(SQLite::Database& db, const char* table, std::size_t n) {
    SQLite::Statement q(db, fmt::format("PRAGMA table_info({})", table));
    std::string out;
    for (std::size_t i = 0; i < n && q.executeStep(); ++i)
        out += fmt::format("{}{} {}", out.empty() ? "" : ", ", q.getColumn("name").getString(),
                           q.getColumn("type").getString());
    return out;
}

}  // namespace

TEST_CASE("run_table_sql has the run columns of every schema version, in their order") {
    auto mine = memory();
    mine.exec(run_table_sql("run"));
    const std::string expected = columns_of(mine, "run", 100);
    CHECK(expected.rfind("run_id INTEGER, campaign_id INTEGER, run_number INTEGER", 0) == 0);
    std::string names;
    {
        SQLite::Statement q(mine, "PRAGMA table_info(run)");
        while (q.executeStep())
            names += fmt::format("{}{}", names.empty() ? "" : ", ", q.getColumn(1).getString());
    }
    CHECK(names == run_column_list());
    const std::string dir = SEQALLOC_SOURCE_DIR;
    for (const std::string& file :
         {dir + "/tests/data/schema_v1.sql", dir + "/tests/data/schema_v2.sql",
          dir + "/tests/data/schema_v3.sql", dir + "/tests/data/schema_v4.sql",
          dir + "/results/schema.sql"}) {
        INFO(file);
        auto db = memory();
        db.exec(slurp(file));
        CHECK(columns_of(db, "run", 19) == expected);
    }
}

TEST_CASE("RunRowReader fills the members of the columns it names, extras by name") {
    auto db = memory();
    db.exec(run_table_sql("run"));
    db.exec(
        fmt::format("INSERT INTO run ({}) VALUES (7, 8, 9, 10, 'case1', 'abc', 5, 'dqn', "
                    "'1.0', 'sha', 'model=m.pt', 'ok', 812.5, 3.25, 400, 60, 2, 'ffff', 0.5)",
                    run_column_list()));
    // Every column, in an order of its own, and two extras around them.
    const RunRowReader all(
        {&RunRow::wall_time, &RunRow::trace_hash, &RunRow::invalid_actions, &RunRow::decisions,
         &RunRow::events, &RunRow::wait_steps, &RunRow::completion_time, &RunRow::status,
         &RunRow::policy_config, &RunRow::policy_sha256, &RunRow::policy_version, &RunRow::policy,
         &RunRow::robots, &RunRow::scenario_hash, &RunRow::scenario, &RunRow::seed,
         &RunRow::run_number, &RunRow::campaign_id, &RunRow::run_id},
        {{"twice", "2 * r.robots"}, {"label", "r.policy || '/' || r.scenario"}});
    SQLite::Statement q(db, "SELECT " + all.select("r") + " FROM run r");
    REQUIRE(q.executeStep());
    const RunRow r = all.read(q);
    CHECK(r.run_id == 7);
    CHECK(r.campaign_id == 8);
    CHECK(r.run_number == 9);
    CHECK(r.seed == 10);
    CHECK(r.scenario == "case1");
    CHECK(r.scenario_hash == "abc");
    CHECK(r.robots == 5);
    CHECK(r.policy == "dqn");
    CHECK(r.policy_version == "1.0");
    CHECK(r.policy_sha256 == "sha");
    CHECK(r.policy_config == "model=m.pt");
    CHECK(r.status == "ok");
    CHECK(r.completion_time == 812.5);
    CHECK(r.wait_steps == 3.25);
    CHECK(r.events == 400);
    CHECK(r.decisions == 60);
    CHECK(r.invalid_actions == 2);
    CHECK(r.trace_hash == "ffff");
    CHECK(r.wall_time == 0.5);
    CHECK(all.extra(q, "label").getString() == "dqn/case1");
    CHECK(all.extra(q, "twice").getInt() == 10);
    CHECK_THROWS_AS(all.extra(q, "none"), std::logic_error);

    // A few columns: the others keep their defaults; the SELECT list is in the reader's order.
    const RunRowReader few({&RunRow::policy, &RunRow::completion_time}, {{"n", "count(*)"}});
    CHECK(few.select("p") ==
          "p.policy AS policy, p.completion_time AS completion_time, "
          "count(*) AS n");
    CHECK(few.columns("p") == "p.policy, p.completion_time");
    SQLite::Statement g(db,
                        "SELECT " + few.select("p") + " FROM run p GROUP BY " + few.columns("p"));
    REQUIRE(g.executeStep());
    const RunRow f = few.read(g);
    CHECK(f.policy == "dqn");
    CHECK(f.completion_time == 812.5);
    CHECK(f.run_id == 0);
    CHECK(f.scenario.empty());
    CHECK(few.extra(g, "n").getInt() == 1);

    CHECK_THROWS_AS(RunRowReader({&RunRow::seed, &RunRow::seed}), std::logic_error);
}

TEST_CASE("RunRowReader::read_all: every row, the run columns and then the row's own") {
    auto db = memory();
    db.exec(run_table_sql("run"));
    db.exec(
        "INSERT INTO run (run_id, policy, completion_time) VALUES (3, 'greedy', 10.5), "
        "(5, 'dqn', 9.25)");
    struct Mine : RunRow {
        std::string tag;
    };
    const RunRowReader rows({&RunRow::run_id, &RunRow::completion_time},
                            {{"tag", "r.policy || '!'"}});
    SQLite::Statement q(db, "SELECT " + rows.select("r") + " FROM run r ORDER BY r.run_id");
    const std::vector<Mine> got =
        rows.read_all<Mine>(q, [&](Mine& m) { m.tag = rows.extra(q, "tag").getString(); });
    REQUIRE(got.size() == 2);
    CHECK(got[0].run_id == 3);
    CHECK(got[0].completion_time == 10.5);
    CHECK(got[0].tag == "greedy!");
    CHECK(got[0].policy.empty());  // not asked for
    CHECK(got[1].run_id == 5);
    CHECK(got[1].completion_time == 9.25);
    CHECK(got[1].tag == "dqn!");
}

TEST_CASE("RunRowReader takes setup's columns from setup over the tables of version 3 on") {
    const RunRowReader rows({&RunRow::run_id, &RunRow::seed, &RunRow::status, &RunRow::policy});
    CHECK(rows.select("r", "s") ==
          "r.run_id AS run_id, s.seed AS seed, r.status AS status, "
          "s.policy AS policy");
    // Every column from the table the reader names: the statement prepares on the schema.
    const RunRowReader all(
        {&RunRow::run_id, &RunRow::campaign_id, &RunRow::run_number, &RunRow::seed,
         &RunRow::scenario, &RunRow::scenario_hash, &RunRow::robots, &RunRow::policy,
         &RunRow::policy_version, &RunRow::policy_sha256, &RunRow::policy_config, &RunRow::status,
         &RunRow::completion_time, &RunRow::wait_steps, &RunRow::events, &RunRow::decisions,
         &RunRow::invalid_actions, &RunRow::trace_hash, &RunRow::wall_time});
    auto db = memory();
    db.exec(slurp(std::string(SEQALLOC_SOURCE_DIR) + "/results/schema.sql"));
    // Each qualified by the wrong table fails to prepare; by the right one it prepares.
    SQLite::Statement ok(db, "SELECT " + all.select("r", "s") +
                                 " FROM run_data r JOIN setup s ON s.setup_id = r.setup_id");
    CHECK_FALSE(ok.executeStep());
    CHECK_THROWS_AS(SQLite::Statement(db, "SELECT " + all.select("s", "r") +
                                              " FROM run_data r JOIN setup s ON s.setup_id = "
                                              "r.setup_id"),
                    SQLite::Exception);
}

TEST_CASE("report_cell keeps a cell on one line; policy_rank orders greedy, dqn, rollout, others") {
    CHECK(report_cell("a|b\nc\x7f\td") == "a/b?c??d");
    CHECK(report_cell("plain é") == "plain é");
    CHECK(policy_rank("greedy") == 0);
    CHECK(policy_rank("dqn") == 1);
    CHECK(policy_rank("rollout") == 2);
    CHECK(policy_rank("random") == 3);
    CHECK(policy_rank("optimum") == 3);
}

TEST_CASE("set_paired: the runs' moments and those of their differences to the paired runs") {
    struct Row {
        double mean = 0, sd = 0, base_mean = 0, diff = 0, diff_sd = 0;
        long long paired = 0;
    } row;
    Moments t, d, base;
    for (double x : {10.0, 12.0, 14.0}) t.add(x);
    for (double x : {1.0, 3.0}) d.add(x);
    for (double x : {9.0, 9.0}) base.add(x);
    set_paired(row, t, d, base);
    CHECK(row.mean == 12.0);
    CHECK(row.sd == 2.0);
    CHECK(row.paired == 2);
    CHECK(row.base_mean == 9.0);
    CHECK(row.diff == 2.0);
    CHECK(row.diff_sd == Approx(std::sqrt(2.0)));
}

namespace {
// What rethrow_naming makes of `e`: its type ("input" | "database") and text.
std::pair<std::string, std::string> rethrown(const SQLite::Exception& e) {
    try {
        try {
            throw e;
        } catch (const SQLite::Exception& x) {
            seqalloc::rethrow_naming(x, "f.db");
        }
    } catch (const SQLite::Exception& x) {
        return {"database", x.what()};
    } catch (const std::runtime_error& x) {
        return {"input", x.what()};
    }
    return {"none", ""};
}
}  // namespace

TEST_CASE("rethrow_naming: not a database is bad input; anything else names the file once") {
    using P = std::pair<std::string, std::string>;
    CHECK(rethrown(SQLite::Exception("file is not a database", SQLITE_NOTADB)) ==
          P{"input", "f.db: file is not a database"});
    CHECK(rethrown(SQLite::Exception("database is locked", SQLITE_BUSY)) ==
          P{"database", "f.db: database is locked"});
    CHECK(rethrown(SQLite::Exception("f.db: damaged database", SQLITE_CORRUPT)) ==
          P{"database", "f.db: damaged database"});
}

TEST_CASE("check_result_input: what check_result_db refuses is InputError naming the field") {
    const auto dir = std::filesystem::temp_directory_path() / "seqalloc_test_run_rows";
    std::filesystem::create_directories(dir);
    const std::string text = (dir / "notes.txt").string(), foreign = (dir / "other.db").string();
    std::ofstream(text) << "not a database at all, just some text that is long enough\n";
    std::filesystem::remove(foreign);
    {
        SQLite::Database db(foreign, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        db.exec("CREATE TABLE notes (x TEXT)");
    }
    for (const std::string& f : {text, foreign}) {
        INFO(f);
        try {
            seqalloc::check_result_input(f, "--from");
            FAIL("accepted");
        } catch (const seqalloc::InputError& e) {
            CHECK(std::string(e.what()).rfind("--from " + f + ": ", 0) == 0);
        }
    }
    std::filesystem::remove_all(dir);
}
