// tests/test_store.cpp — what the results database says, through the real CLI: typed
// parameters and every key of every run, the files a run read and the plugin that ran; a
// database of schema version 1 migrated, resumed, merged and reported; the plugin folders;
// every query file with one row per configuration.
#include <SQLiteCpp/SQLiteCpp.h>
#include <fmt/format.h>
#include <sqlite3.h>
#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "core/campaign/campaign.hpp"
#include "core/config/scenario.hpp"
#include "core/config/scenario_io.hpp"
#include "core/config/sha256.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "results/result_store.hpp"

namespace fs = std::filesystem;
using namespace seqalloc;

namespace {

struct Outcome {
    int code = -1;
    std::string out, err;
};

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// Runs the shell command `cmd` in folder `dir`, stdout and stderr captured.
Outcome sh(const std::string& cmd, const fs::path& dir) {
    const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const int status = std::system(
        fmt::format("cd '{}' && {} >'{}' 2>'{}'", dir.string(), cmd, out.string(), err.string())
            .c_str());
    Outcome o;
    o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = slurp(out);
    o.err = slurp(err);
    return o;
}

std::string exe() {
    return test::seqalloc_exe();
}
std::string source(const std::string& rel) {
    return std::string(SEQALLOC_SOURCE_DIR) + "/" + rel;
}
std::string case1() {
    return source("scenarios/case1.ini");
}
std::string builtin_plugin(const char* name) {
    return fs::weakly_canonical(fs::path(SEQALLOC_TEST_PLUGIN_DIR) /
                                fmt::format("seqalloc_{}.so", name))
        .string();
}

// A text cell of one query, or the first row's first column.
std::string sql_text(const fs::path& db, const std::string& sql) {
    SQLite::Database d(db.string(), SQLite::OPEN_READONLY);
    SQLite::Statement q(d, sql);
    return q.executeStep() ? q.getColumn(0).getString() : std::string("<no row>");
}

// Every campaign run of a database, by run key: the run's columns but ids and wall time, its
// campaign's provenance, and its run_param (with each value's type), lower_bound and scalar rows.
std::map<std::string, std::string> dump(const fs::path& db) {
    SQLite::Database d(db.string(), SQLite::OPEN_READONLY);
    const std::string value =
        "CASE typeof(value) WHEN 'real' THEN printf('%!.17g', value) ELSE quote(value) END";
    const std::string rows =
        "(SELECT group_concat(name || '=' || typeof(value) || ':' || {}, ';') "
        "FROM (SELECT name, value FROM {} x WHERE x.run_id = r.run_id "
        "ORDER BY name))";
    SQLite::Statement q(
        d, fmt::format("SELECT l.run_key, l.run_index, l.experiment, r.run_number, r.seed, "
                       "r.scenario, r.scenario_hash, r.robots, r.policy, r.policy_version, "
                       "r.policy_sha256, r.policy_config, r.policy_path, r.status, "
                       "r.completion_time, r.wait_steps, r.events, r.decisions, "
                       "r.invalid_actions, r.trace_hash, c.name, c.kind, c.git_commit, "
                       "c.source_text, {}, {}, {} FROM campaign_run l JOIN run r USING (run_id) "
                       "JOIN campaign c ON c.campaign_id = r.campaign_id",
                       fmt::format(fmt::runtime(rows), value, "run_param"),
                       fmt::format(fmt::runtime(rows), value, "lower_bound"),
                       fmt::format(fmt::runtime(rows), value, "scalar")));
    std::map<std::string, std::string> out;
    while (q.executeStep()) {
        std::string row;
        for (int i = 1; i < q.getColumnCount(); ++i) row += q.getColumn(i).getString() + "|";
        out[q.getColumn(0).getString()] = row;
    }
    return out;
}

// A campaign of 3 ideal and 3 chain runs of greedy on case 1.
void write_campaign(const fs::path& file) {
    std::ofstream(file) << fmt::format(
        "[campaign]\nname = old\nscenario = {}\npolicy = greedy\nreplications = 3\n[ideal]\n"
        "[chain]\ncomm = chain\nhop_delay = 0.01\n",
        case1());
}

// Text as version 1 stored it (Key::get): integers whole, reals in their shortest form.
std::string v1_text(const SQLite::Column& c) {
    if (c.getType() == SQLITE_INTEGER) return std::to_string(c.getInt64());
    if (c.getType() == SQLITE_FLOAT) return keys::num(c.getDouble());
    return c.getString();
}

bool is_comm_key(const std::string& name) {
    return keys::find(comm::comm_keys(), name) != nullptr;
}

// A database as schema version 1 would hold the campaign runs of `from` whose run index is
// even: built from the old schema's SQL, values as text, no communication keys for ideal runs.
void make_v1_db(const fs::path& from, const fs::path& to) {
    SQLite::Database d(to.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    d.exec(slurp(source("tests/data/schema_v1.sql")));
    d.exec("PRAGMA user_version = 1");
    d.exec("ATTACH DATABASE '" + from.string() + "' AS n");
    d.exec("CREATE TEMP TABLE pick AS SELECT run_id FROM n.campaign_run WHERE run_index % 2 = 0");
    d.exec("INSERT INTO campaign SELECT * FROM n.campaign");
    d.exec(
        "INSERT INTO run SELECT run_id, campaign_id, run_number, seed, scenario, scenario_hash, "
        "robots, policy, policy_version, policy_sha256, policy_config, status, completion_time, "
        "wait_steps, events, decisions, invalid_actions, trace_hash, wall_time FROM n.run "
        "WHERE run_id IN (SELECT run_id FROM pick)");
    for (const char* t : {"lower_bound", "scalar", "campaign_run"})
        d.exec(
            fmt::format("INSERT INTO {0} SELECT * FROM n.{0} WHERE run_id IN (SELECT run_id "
                        "FROM pick)",
                        t));
    SQLite::Statement q(d,
                        "SELECT p.run_id, p.name, p.value, (SELECT value FROM n.run_param c WHERE "
                        "c.run_id = p.run_id AND c.name = 'comm') FROM n.run_param p WHERE "
                        "p.run_id IN (SELECT run_id FROM pick)");
    SQLite::Statement ins(d, "INSERT INTO run_param (run_id, name, value) VALUES (?, ?, ?)");
    while (q.executeStep()) {
        const std::string name = q.getColumn(1).getString();
        if (is_comm_key(name) && q.getColumn(3).getString() == "ideal") continue;
        ins.bind(1, q.getColumn(0).getInt64());
        ins.bind(2, name);
        ins.bind(3, v1_text(q.getColumn(2)));
        ins.exec();
        ins.reset();
    }
    d.exec("DETACH DATABASE n");
}

// A database as schema version 2 holds the runs of `from` (all of them, every column): built
// from that schema's SQL, rows copied through version 3's views.
void make_v2_db(const fs::path& from, const fs::path& to) {
    SQLite::Database d(to.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    d.exec(slurp(source("tests/data/schema_v2.sql")));
    d.exec("PRAGMA user_version = 2");
    d.exec("ATTACH DATABASE '" + from.string() + "' AS n");
    for (const char* t : {"campaign", "run", "run_param", "lower_bound", "scalar", "campaign_run"})
        d.exec(fmt::format("INSERT INTO {0} SELECT * FROM n.{0}", t));
    d.exec("DETACH DATABASE n");
}

// The columns of a table, in order.
std::vector<std::string> table_columns(const fs::path& db, const std::string& table) {
    SQLite::Database d(db.string(), SQLite::OPEN_READONLY);
    SQLite::Statement q(d, "PRAGMA table_info(" + table + ")");
    std::vector<std::string> out;
    while (q.executeStep()) out.push_back(q.getColumn(1).getString());
    return out;
}

// A database as schema version 3 holds the runs of `from` (all of them): built from that
// schema's SQL, campaign_run (a table there) copied from version 4's view.
void make_v3_db(const fs::path& from, const fs::path& to) {
    {
        SQLite::Database d(to.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        d.exec(slurp(source("tests/data/schema_v3.sql")));
        d.exec("PRAGMA user_version = 3");
    }
    std::string cols;  // version 3's run_data columns (version 5 appended the failure ones)
    for (const auto& c : table_columns(to, "run_data")) cols += (cols.empty() ? "" : ", ") + c;
    SQLite::Database d(to.string(), SQLite::OPEN_READWRITE);
    d.exec("ATTACH DATABASE '" + from.string() + "' AS n");
    for (const char* t : {"campaign", "param_set", "param_set_row", "setup", "scalar_extra",
                          "lower_bound_extra", "campaign_run"})
        d.exec(fmt::format("INSERT INTO {0} SELECT * FROM n.{0}", t));
    d.exec(fmt::format("INSERT INTO run_data ({0}) SELECT {0} FROM n.run_data", cols));
    d.exec("DETACH DATABASE n");
}

// A database as schema version 4 holds the runs of `from` (all of them, every column but the
// robot-failure scalars version 5 added): built from that schema's SQL.
void make_v4_db(const fs::path& from, const fs::path& to) {
    {
        SQLite::Database d(to.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        d.exec(slurp(source("tests/data/schema_v4.sql")));
        d.exec("PRAGMA user_version = 4");
    }
    std::string cols;
    for (const auto& c : table_columns(to, "run_data")) cols += (cols.empty() ? "" : ", ") + c;
    SQLite::Database d(to.string(), SQLite::OPEN_READWRITE);
    d.exec("ATTACH DATABASE '" + from.string() + "' AS n");
    for (const char* t : {"campaign", "param_set", "param_set_row", "setup", "scalar_extra",
                          "lower_bound_extra", "campaign_run_name", "campaign_run_experiment"})
        d.exec(fmt::format("INSERT INTO {0} SELECT * FROM n.{0}", t));
    d.exec(fmt::format("INSERT INTO run_data ({0}) SELECT {0} FROM n.run_data", cols));
    d.exec("INSERT INTO campaign_run_data SELECT * FROM n.campaign_run_data");
    d.exec("DETACH DATABASE n");
}

std::vector<std::string> split(const std::string& text, char sep) {
    std::vector<std::string> out;
    std::size_t at = 0;
    for (std::size_t end; (end = text.find(sep, at)) != std::string::npos; at = end + 1)
        out.push_back(text.substr(at, end - at));
    out.push_back(text.substr(at));
    return out;
}

// A row of dump() as version 1 stored it: no plugin path, and for an ideal run no
// communication key but comm itself.
std::string as_v1(const std::string& row, const std::string& policy_path) {
    std::string out;
    for (const std::string& column : split(row, '|')) {
        std::string kept = column == policy_path ? "" : column;
        if (column.find("comm=text:'ideal'") != std::string::npos) {
            kept.clear();
            for (const std::string& item : split(column, ';')) {
                const std::string name = item.substr(0, item.find('='));
                if (!is_comm_key(name) || name == "comm") kept += (kept.empty() ? "" : ";") + item;
            }
        }
        out += (out.empty() ? "" : "|") + kept;
    }
    return out;
}

}  // namespace

TEST_CASE("store: run_param holds every scenario and communication key, numbers as numbers") {
    const fs::path d = test::fresh_temp_dir("store_typed");
    REQUIRE(sh(exe() + " run --scenario " + case1() + " --policy greedy --runs 3 -q --db t.db", d)
                .code == 0);
    REQUIRE(sh(exe() + " run --scenario " + case1() +
                   " --comm chain --loss_model gilbert --loss_rate 0.1 --hop_delay 0.02 "
                   "--policy greedy --runs 2 -q --db t.db",
               d)
                .code == 0);
    const fs::path db = d / "t.db";
    // Numbers compare as numbers: as text, every '5' was > 10.
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM run_param WHERE name = 'robots' AND value "
                           "> 10") == 0);
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM run_param WHERE name = 'robots' AND value "
                           "= 5") == 5);
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM run_param WHERE name = 'p_leak' AND value "
                           "< 0.01") == 5);
    // ... and the stream layout (run_param `streams`).
    const std::size_t keys = scenario_table().size() + comm::comm_keys().size() + 1;
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM run_param WHERE name = 'streams' AND value "
                           "= 2 AND typeof(value) = 'integer'") == 5);
    CHECK(test::sql_scalar(db, fmt::format("SELECT count(*) FROM (SELECT run_id FROM run_param "
                                           "GROUP BY run_id HAVING count(*) = {})",
                                           keys)) == 5);
    auto type_of = [&](std::string_view name) {
        return sql_text(db, fmt::format("SELECT group_concat(DISTINCT typeof(value)) FROM "
                                        "run_param WHERE name = '{}'",
                                        name));
    };
    auto expected = [](keys::Kind k) {
        return k == keys::Kind::integer ? "integer" : k == keys::Kind::real ? "real" : "text";
    };
    for (const auto& k : scenario_table()) CHECK(type_of(k.name) == expected(k.kind));
    for (const auto& k : comm::comm_keys()) CHECK(type_of(k.name) == expected(k.kind));
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM run_param WHERE name = 'comm' AND value = "
                           "'ideal'") == 3);
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM run_param WHERE name = 'loss_model' AND "
                           "value = 'gilbert'") == 2);
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM run_param WHERE name = 'loss_rate' AND "
                           "value = 0.1") == 2);
    CHECK(test::sql_scalar(db, "PRAGMA user_version") == 5);
    fs::remove_all(d);
}

TEST_CASE("store: every run records the SHA-256 of the model it read and its plugin's path") {
    const fs::path d = test::fresh_temp_dir("store_model");
    fs::create_directories(d / "sub");
    REQUIRE(sh(exe() + " train --policy dqn --preset paper --scenario " + case1() +
                   " --experiences 300 --updates 50 --no-store --out m.dqn -q",
               d)
                .code == 0);
    const std::string run = exe() + " run --scenario " + case1() + " -q --db m.db ";
    REQUIRE(sh(run + "--policy dqn --model m.dqn --runs 2", d).code == 0);
    REQUIRE(sh(run + "--policy rollout --base dqn --model m.dqn --runs 1", d).code == 0);
    REQUIRE(sh(run + "--policy greedy --runs 1", d).code == 0);
    std::ofstream(d / "sub" / "c.ini") << fmt::format(
        "[campaign]\nscenario = {}\npolicy = dqn\ndqn.model = ../m.dqn\nreplications = 1\n",
        case1());
    REQUIRE(sh(exe() + " campaign sub/c.ini -q --db m.db", d).code == 0);
    const fs::path db = d / "m.db";
    const std::string sha = sha256_file_hex((d / "m.dqn").string());
    const char* per_policy =
        "SELECT group_concat(r.policy || ':' || p.name || '=' || p.value, ' ') FROM run r "
        "JOIN run_param p ON p.run_id = r.run_id AND p.name LIKE '%sha256' WHERE r.policy = '{}'";
    CHECK(sql_text(db, fmt::format(fmt::runtime(per_policy), "dqn")) ==
          fmt::format("dqn:model_sha256={0} dqn:model_sha256={0} dqn:model_sha256={0}", sha));
    CHECK(sql_text(db, fmt::format(fmt::runtime(per_policy), "rollout")) ==
          "rollout:model_sha256=" + sha);
    CHECK(sql_text(db, fmt::format(fmt::runtime(per_policy), "greedy")).empty());
    for (const char* p : {"dqn", "rollout", "greedy"})
        CHECK(sql_text(db, fmt::format("SELECT group_concat(DISTINCT policy_path) FROM run WHERE "
                                       "policy = '{}'",
                                       p)) == builtin_plugin(p));
    fs::remove_all(d);
}

TEST_CASE("store: a fine-tuned model's row names its parent by SHA-256 (policy iteration)") {
    const fs::path d = test::fresh_temp_dir("store_parent");
    const std::string train = exe() + " train --policy dqn --preset paper --scenario " + case1() +
                              " --experiences 300 --updates 50 -q --db t.db ";
    REQUIRE(sh(train + "--out m0.dqn", d).code == 0);
    REQUIRE(sh(train + "--out m1.dqn --policy-opt init=m0.dqn --from-policy rollout --base-model "
                       "m0.dqn",
               d)
                .code == 0);
    const fs::path db = d / "t.db";
    CHECK(sql_text(db, "SELECT coalesce(parent_sha256, 'none') FROM model ORDER BY model_id") ==
          "none");  // the first row; sql_text returns the first value
    CHECK(sql_text(db, "SELECT parent_sha256 FROM model WHERE path LIKE '%m1.dqn'") ==
          sha256_file_hex((d / "m0.dqn").string()));
    CHECK(sql_text(db, "SELECT count(*) FROM model WHERE header LIKE '%parent_sha256=%'") == "1");
    const auto missing = sh(train + "--out m2.dqn --policy-opt init=nosuch.dqn", d);
    CHECK(missing.code == 2);
    CHECK(missing.err.find("dqn.init = nosuch.dqn: cannot open") != std::string::npos);
    CHECK(!fs::exists(d / "m2.dqn"));
    const auto device = sh(train + "--out m3.dqn --policy-opt init=/dev/zero", d);  // not hashed
    CHECK(device.code == 2);
    CHECK(device.err.find("dqn.init = /dev/zero: cannot open") != std::string::npos);
    fs::remove_all(d);
}

TEST_CASE("store: merge copies every row and column of every run") {
    const fs::path d = test::fresh_temp_dir("store_merge");
    write_campaign(d / "c.ini");
    REQUIRE(sh(exe() + " campaign c.ini -q --db one.db", d).code == 0);
    for (int i = 0; i < 2; ++i)
        REQUIRE(
            sh(exe() + fmt::format(" campaign c.ini -q --shard {}/2 --db s{}.db", i, i), d).code ==
            0);
    REQUIRE(sh(exe() + " merge all.db s0.db s1.db", d).code == 0);
    const auto one = dump(d / "one.db"), all = dump(d / "all.db");
    CHECK(one.size() == 6);
    CHECK(one == all);
    CHECK(test::sql_scalar(d / "all.db", "SELECT count(*) FROM run WHERE policy_path = ''") == 0);
    fs::remove_all(d);
}

TEST_CASE("store: a version-1 database is read as it is, and migrated when written to") {
    const fs::path d = test::fresh_temp_dir("store_v1");
    write_campaign(d / "c.ini");
    REQUIRE(sh(exe() + " campaign c.ini -q --db full.db", d).code == 0);
    make_v1_db(d / "full.db", d / "old.db");
    fs::copy_file(d / "old.db", d / "merge_in.db");
    fs::copy_file(d / "old.db", d / "report_in.db");
    // Read only: report and merge leave the file as it is.
    REQUIRE(sh(exe() + " report --db report_in.db --out fig", d).code == 0);
    CHECK(fs::exists(d / "fig" / "report.md"));
    CHECK(test::sql_scalar(d / "report_in.db", "PRAGMA user_version") == 1);
    // The wide table of a version-1 file: its 3 runs, no plugin path (version 1 has none).
    REQUIRE(sh(exe() + " export --db report_in.db --campaign old --format jsonl --out e.jsonl", d)
                .code == 0);
    const std::string wide = slurp(d / "e.jsonl");
    CHECK(std::count(wide.begin(), wide.end(), '\n') == 3);
    CHECK(wide.find("\"policy_path\":\"\"") != std::string::npos);
    CHECK(wide.find("\"bound_greedy\":") != std::string::npos);
    CHECK(test::sql_scalar(d / "report_in.db", "PRAGMA user_version") == 1);
    REQUIRE(sh(exe() + " merge merged.db merge_in.db", d).code == 0);
    CHECK(test::sql_scalar(d / "merge_in.db", "PRAGMA user_version") == 1);
    // Resumed: migrated, then the three missing runs.
    const Outcome resumed = sh(exe() + " campaign c.ini --json --db old.db", d);
    REQUIRE(resumed.code == 0);
    CHECK(resumed.out.find("\"runs_done\":3") != std::string::npos);
    CHECK(resumed.out.find("\"runs_skipped\":3") != std::string::npos);
    CHECK(test::sql_scalar(d / "old.db", "PRAGMA user_version") == 5);
    const auto full = dump(d / "full.db"), old = dump(d / "old.db"), merged = dump(d / "merged.db");
    REQUIRE(full.size() == 6);
    REQUIRE(old.size() == 6);
    REQUIRE(merged.size() == 3);
    const std::string path = builtin_plugin("greedy");
    for (const auto& [key, row] : full) {
        INFO(key);
        REQUIRE(old.count(key));
        if (!merged.count(key)) {  // stored by this build
            CHECK(old.at(key) == row);
            continue;
        }
        // Stored by version 1: no plugin path; numbers typed back exactly; for ideal runs
        // comm = ideal and no further communication keys.
        const std::string expected = as_v1(row, path);
        CHECK(expected != row);
        CHECK(old.at(key) == expected);
        CHECK(merged.at(key) == expected);
    }
    fs::remove_all(d);
}

TEST_CASE("store: schema 3 stores a parameter set and a setup once for all their runs") {
    const fs::path d = test::fresh_temp_dir("store_v3");
    const std::string run = exe() + " run -q --db t.db --policy greedy --scenario " + case1();
    REQUIRE(sh(run + " --runs 40", d).code == 0);
    REQUIRE(sh(run + " --runs 10 --first-run 40", d).code == 0);  // same configuration
    REQUIRE(sh(run + " --runs 20 --comm chain --hop_delay 0.01", d).code == 0);
    const fs::path db = d / "t.db";
    const long long keys =  // with the stream layout (run_param `streams`)
        static_cast<long long>(scenario_table().size() + comm::comm_keys().size() + 1);
    // Rows are stored per distinct set, not per run: 2 sets x 33 rows for 70 runs.
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM param_set") == 2);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM param_set_row") == 2 * keys);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM setup") == 2);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM run_data") == 70);
    // The views give version 2's rows: every key of every run, 3 bounds and the instance bound
    // each, 6 scalars and 12 more for the chain runs.
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM run") == 70);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM run_param") == 70 * keys);
    CHECK(test::sql_scalar(db, "SELECT count(DISTINCT run_id) FROM run_param") == 70);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM lower_bound") == 70 * 4);
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM lower_bound b JOIN run r ON r.run_id = "
                           "b.run_id WHERE b.name = 'instance' AND b.value <= "
                           "r.completion_time AND b.value > 0") == 70);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM scalar") == 70 * 6 + 20 * 12);
    CHECK(sql_text(db, "SELECT group_concat(DISTINCT typeof(value)) FROM scalar") == "real");
    CHECK(sql_text(db, "SELECT group_concat(DISTINCT typeof(value)) FROM lower_bound") == "real");
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM scalar WHERE name = 'messages_sent' AND "
                           "value > 0") == 20);
    // The hash is of the rows, whatever their order.
    StoredParams rows = stored_params(ScenarioDef{});
    StoredParams reversed(rows.rbegin(), rows.rend());
    CHECK(param_set_hash(rows) == param_set_hash(reversed));
    rows[0].value = std::string("other");
    CHECK(param_set_hash(rows) != param_set_hash(reversed));
    CHECK(sql_text(db, "SELECT hash FROM param_set WHERE param_set_id = 1") ==
          param_set_hash(stored_params(read_scenario_file(case1()))));
    fs::remove_all(d);
}

TEST_CASE("store: a version-2 database is read as it is, migrated when written to, merged") {
    const fs::path d = test::fresh_temp_dir("store_v2");
    write_campaign(d / "c.ini");
    REQUIRE(sh(exe() + " campaign c.ini -q --db full.db", d).code == 0);
    make_v2_db(d / "full.db", d / "old.db");
    fs::copy_file(d / "old.db", d / "merge_in.db");
    fs::copy_file(d / "old.db", d / "report_in.db");
    REQUIRE(sh(exe() + " report --db report_in.db --out fig", d).code == 0);
    CHECK(fs::exists(d / "fig" / "report.md"));
    CHECK(test::sql_scalar(d / "report_in.db", "PRAGMA user_version") == 2);
    REQUIRE(sh(exe() + " export --db report_in.db --out e.csv", d).code == 0);
    const std::string wide = slurp(d / "e.csv");
    CHECK(std::count(wide.begin(), wide.end(), '\n') == 1 + 6);
    // Merged with a version-3 copy of the same runs: nothing twice, not even a parameter set.
    REQUIRE(sh(exe() + " merge merged.db merge_in.db full.db", d).code == 0);
    CHECK(test::sql_scalar(d / "merge_in.db", "PRAGMA user_version") == 2);
    // Written to: migrated; a finished campaign is resumed with nothing to do.
    const Outcome resumed = sh(exe() + " campaign c.ini --json --db old.db", d);
    REQUIRE(resumed.code == 0);
    CHECK(resumed.out.find("\"runs_done\":0") != std::string::npos);
    CHECK(test::sql_scalar(d / "old.db", "PRAGMA user_version") == 5);
    const auto full = dump(d / "full.db");
    REQUIRE(full.size() == 6);
    CHECK(dump(d / "old.db") == full);
    CHECK(dump(d / "merged.db") == full);
    for (const char* db : {"old.db", "merged.db", "full.db"}) {
        INFO(db);
        CHECK(test::sql_scalar(d / db, "SELECT count(*) FROM param_set") == 2);  // ideal, chain
        CHECK(test::sql_scalar(d / db, "SELECT count(*) FROM setup") == 2);
        CHECK(test::sql_scalar(d / db, "SELECT count(*) FROM run_data") == 6);
    }
    // Further runs go on the migrated file's parameter sets.
    REQUIRE(
        sh(exe() + " run -q --db old.db --policy greedy --runs 2 --scenario " + case1(), d).code ==
        0);
    CHECK(test::sql_scalar(d / "old.db", "SELECT count(*) FROM param_set") == 2);
    fs::remove_all(d);
}

TEST_CASE("store: a version-3 database is read as it is, migrated when written to, merged") {
    const fs::path d = test::fresh_temp_dir("store_v3_links");
    write_campaign(d / "c.ini");
    REQUIRE(sh(exe() + " campaign c.ini -q --db full.db", d).code == 0);
    make_v3_db(d / "full.db", d / "old.db");
    REQUIRE(test::sql_scalar(d / "old.db", "SELECT count(*) FROM campaign_run") == 6);
    fs::copy_file(d / "old.db", d / "merge_in.db");
    fs::copy_file(d / "old.db", d / "report_in.db");
    REQUIRE(sh(exe() + " report --db report_in.db --campaign old --out fig", d).code == 0);
    CHECK(fs::exists(d / "fig" / "report.md"));
    CHECK(test::sql_scalar(d / "report_in.db", "PRAGMA user_version") == 3);
    // Merged with a version-4 copy of the same runs: nothing twice.
    REQUIRE(sh(exe() + " merge merged.db merge_in.db full.db", d).code == 0);
    CHECK(test::sql_scalar(d / "merge_in.db", "PRAGMA user_version") == 3);
    CHECK(test::sql_scalar(d / "merged.db", "SELECT count(*) FROM run_data") == 6);
    // Written to: migrated (campaign_run becomes the view, same rows); nothing left to do.
    const Outcome resumed = sh(exe() + " campaign c.ini --json --db old.db", d);
    REQUIRE(resumed.code == 0);
    CHECK(resumed.out.find("\"runs_done\":0") != std::string::npos);
    CHECK(resumed.out.find("\"runs_skipped\":6") != std::string::npos);
    CHECK(test::sql_scalar(d / "old.db", "PRAGMA user_version") == 5);
    CHECK(sql_text(d / "old.db", "SELECT type FROM sqlite_master WHERE name = 'campaign_run'") ==
          "view");
    const auto full = dump(d / "full.db");
    REQUIRE(full.size() == 6);
    CHECK(dump(d / "old.db") == full);
    CHECK(dump(d / "merged.db") == full);
    fs::remove_all(d);
}

TEST_CASE("store: a version-4 database is read as it is, migrated when written to, merged") {
    const fs::path d = test::fresh_temp_dir("store_v4_failures");
    write_campaign(d / "c.ini");
    REQUIRE(sh(exe() + " campaign c.ini -q --db full.db", d).code == 0);
    make_v4_db(d / "full.db", d / "old.db");
    REQUIRE(test::sql_scalar(d / "old.db", "SELECT count(*) FROM campaign_run") == 6);
    REQUIRE(table_columns(d / "old.db", "run_data").size() + 8 ==
            table_columns(d / "full.db", "run_data").size());
    fs::copy_file(d / "old.db", d / "merge_in.db");
    fs::copy_file(d / "old.db", d / "report_in.db");
    REQUIRE(sh(exe() + " report --db report_in.db --campaign old --out fig", d).code == 0);
    CHECK(fs::exists(d / "fig" / "report.md"));
    CHECK(slurp(d / "fig" / "report.md").find("Robot failures") == std::string::npos);
    REQUIRE(sh(exe() + " export --db report_in.db --out e.csv", d).code == 0);
    const std::string wide = slurp(d / "e.csv");
    CHECK(std::count(wide.begin(), wide.end(), '\n') == 1 + 6);
    CHECK(test::sql_scalar(d / "report_in.db", "PRAGMA user_version") == 4);
    // Merged with a version-5 copy of the same runs: nothing twice.
    REQUIRE(sh(exe() + " merge merged.db merge_in.db full.db", d).code == 0);
    CHECK(test::sql_scalar(d / "merge_in.db", "PRAGMA user_version") == 4);
    CHECK(test::sql_scalar(d / "merged.db", "SELECT count(*) FROM run_data") == 6);
    // Written to: migrated (the failure columns appended, NULL); nothing left to do.
    const Outcome resumed = sh(exe() + " campaign c.ini --json --db old.db", d);
    REQUIRE(resumed.code == 0);
    CHECK(resumed.out.find("\"runs_done\":0") != std::string::npos);
    CHECK(test::sql_scalar(d / "old.db", "PRAGMA user_version") == 5);
    // The same columns in the same order as a new file's, so either file takes the same SQL.
    CHECK(table_columns(d / "old.db", "run_data") == table_columns(d / "full.db", "run_data"));
    CHECK(test::sql_scalar(d / "old.db",
                           "SELECT count(*) FROM run_data WHERE robot_failures IS NOT NULL OR "
                           "split_max_steps IS NOT NULL") == 0);
    const auto full = dump(d / "full.db");
    REQUIRE(full.size() == 6);
    CHECK(dump(d / "old.db") == full);
    CHECK(dump(d / "merged.db") == full);
    // A run with failures on goes into the migrated file with its eight scalars.
    REQUIRE(sh(exe() + " run -q --db old.db --policy greedy --runs 2 --mtbf 100000 --scenario " +
                   case1(),
               d)
                .code == 0);
    CHECK(
        test::sql_scalar(d / "old.db",
                         "SELECT count(*) FROM scalar WHERE name IN ('robot_failures', 'repairs', "
                         "'tasks_lost', 'tasks_released', 'work_lost_steps', 'splits', "
                         "'split_steps', 'split_max_steps')") == 2 * 8);
    fs::remove_all(d);
}

namespace {
// Each run's status, completion time, scalars and bounds, by run number.
std::map<long long, std::string> run_rows(const fs::path& db) {
    SQLite::Database d(db.string(), SQLite::OPEN_READONLY);
    const char* rows =
        "COALESCE((SELECT group_concat(name || '=' || typeof(value) || ':' || value, ';') FROM "
        "(SELECT name, value FROM {} x WHERE x.run_id = r.run_id ORDER BY name)), '')";
    SQLite::Statement q(
        d, fmt::format("SELECT r.run_number, r.status || ' ' || printf('%.1f', r.completion_time) "
                       "|| ' | ' || {} || ' | ' || {} FROM run r",
                       fmt::format(fmt::runtime(rows), "scalar"),
                       fmt::format(fmt::runtime(rows), "lower_bound")));
    std::map<long long, std::string> out;
    while (q.executeStep()) out[q.getColumn(0).getInt64()] = q.getColumn(1).getString();
    return out;
}
}  // namespace

TEST_CASE("store: robot-failure scalars and the failure bound, only for runs with failures") {
    const fs::path d = test::fresh_temp_dir("store_failures");
    const fs::path db = d / "f.db";
    ScenarioDef on = read_scenario_file(case1());
    on.failure.mtbf = 200;
    on.failure.scripted = "120:3";
    const ScenarioDef off = read_scenario_file(case1());
    REQUIRE(on.failure.on());
    REQUIRE(!off.failure.on());
    {
        ResultStore store(db.string());
        auto tx = store.begin();
        CampaignInfo info;
        info.name = "failures";
        const std::int64_t c = store.add_campaign(info);
        RunRecord rec;
        rec.policy = "greedy";
        rec.bounds = lower_bounds(on.info());
        auto add = [&](const ScenarioDef& s, std::uint64_t number, RunStatus status, double bound) {
            rec.scenario = &s;
            rec.scenario_hash = s.hash();
            rec.run_number = number;
            rec.result.status = status;
            rec.result.completion_steps = 900 + static_cast<double>(number);
            rec.result.failure = FailureStats{3, 1, 2, 4, 12.5, 2, 30.25, 20.0};
            rec.bounds.failure = bound;
            store.add_run(c, rec);
        };
        add(on, 0, RunStatus::failed, 812.5);
        add(on, 1, RunStatus::ok, std::numeric_limits<double>::infinity());  // not stored
        add(off, 2, RunStatus::ok, 812.5);  // failures off: neither scalars nor bound
        tx.commit();
    }
    CHECK(sql_text(db,
                   "SELECT group_concat(status) FROM (SELECT status FROM run ORDER BY "
                   "run_number)") == "failed,ok,ok");
    const char* failure_scalars =
        "SELECT COALESCE(group_concat(name || '=' || value, ' '), '') FROM (SELECT s.name, "
        "s.value FROM scalar s JOIN run r ON r.run_id = s.run_id WHERE r.run_number = {} AND "
        "s.name IN ('robot_failures', 'repairs', 'tasks_lost', 'tasks_released', "
        "'work_lost_steps', "
        "'splits', 'split_steps', 'split_max_steps') ORDER BY s.name)";
    const std::string stored =
        "repairs=1.0 robot_failures=3.0 split_max_steps=20.0 split_steps=30.25 splits=2.0 "
        "tasks_lost=2.0 tasks_released=4.0 work_lost_steps=12.5";
    CHECK(sql_text(db, fmt::format(fmt::runtime(failure_scalars), 0)) == stored);
    CHECK(sql_text(db, fmt::format(fmt::runtime(failure_scalars), 1)) == stored);
    CHECK(sql_text(db, fmt::format(fmt::runtime(failure_scalars), 2)).empty());  // NULL
    CHECK(
        test::sql_scalar(db,
                         "SELECT count(*) FROM run_data WHERE run_number = 2 AND robot_failures IS "
                         "NULL AND repairs IS NULL AND tasks_lost IS NULL AND tasks_released "
                         "IS NULL AND work_lost_steps IS NULL AND splits IS NULL AND "
                         "split_steps IS NULL AND split_max_steps IS NULL") == 1);
    CHECK(sql_text(db, "SELECT group_concat(DISTINCT typeof(value)) FROM scalar") == "real");
    // The bound: a row `failure` of run 0 only (run 1's is not finite, run 2 has no failures).
    CHECK(sql_text(db,
                   "SELECT group_concat(r.run_number || ':' || b.value) FROM lower_bound b "
                   "JOIN run r ON r.run_id = b.run_id WHERE b.name = 'failure'") == "0:812.5");
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM lower_bound") == 3 * 3 + 1);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM setup") == 2);  // the bound is no identity
    // Merged and exported: the same rows.
    REQUIRE(sh(exe() + " merge m.db f.db", d).code == 0);
    const auto rows = run_rows(db);
    REQUIRE(rows.size() == 3);
    CHECK(run_rows(d / "m.db") == rows);
    CHECK(rows.at(0).rfind("failed 900.0 | ", 0) == 0);
    CHECK(rows.at(0).find("failure=real:812.5") != std::string::npos);
    REQUIRE(sh(exe() + " export --db f.db --format jsonl --out e.jsonl", d).code == 0);
    const std::string wide = slurp(d / "e.jsonl");
    CHECK(wide.find("\"bound_failure\":812.5") != std::string::npos);
    CHECK(wide.find("\"split_steps\":30.25") != std::string::npos);
    CHECK(wide.find("\"status\":\"failed\"") != std::string::npos);
    fs::remove_all(d);
}

TEST_CASE("store: schema 4 keeps a campaign run's key as 32 bytes, stored once") {
    const fs::path d = test::fresh_temp_dir("store_v4_links");
    write_campaign(d / "c.ini");
    REQUIRE(sh(exe() + " campaign c.ini -q --db t.db", d).code == 0);
    const fs::path db = d / "t.db";
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM campaign_run_data") == 6);
    CHECK(test::sql_scalar(db,
                           "SELECT count(*) FROM campaign_run_data WHERE typeof(run_key) = "
                           "'blob' AND length(run_key) = 32") == 6);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM campaign_run_name") == 1);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM campaign_run_experiment") == 2);
    // The view gives the key in hex, the names as text: the run identity's SHA-256.
    const Campaign c = load_campaign((d / "c.ini").string());
    const std::string last = c.runs.back().key;
    CHECK(sql_text(db,
                   "SELECT campaign_name || ' ' || experiment || ' ' || run_index FROM "
                   "campaign_run WHERE run_key = '" +
                       last + "'") == "old chain 5");
    CHECK(last ==
          sha256_hex(run_identity(c.points[c.runs.back().point], c.runs.back().run_number)));
    // The database refuses a second row for one (campaign, key), and a second for one run.
    SQLite::Database w(db.string(), SQLite::OPEN_READWRITE);
    CHECK_THROWS(
        w.exec("INSERT INTO campaign_run_data SELECT run_id + 100, name_id, run_key, "
               "run_index, experiment_id FROM campaign_run_data LIMIT 1"));
    CHECK_THROWS(
        w.exec("INSERT INTO campaign_run_data SELECT run_id, name_id, randomblob(32), "
               "run_index, experiment_id FROM campaign_run_data LIMIT 1"));
    // Resumed after losing two links (and their runs): exactly those two are run again.
    w.exec("DELETE FROM campaign_run_data WHERE run_index IN (1, 4)");
    const Outcome resumed = sh(exe() + " campaign c.ini --json --db t.db", d);
    REQUIRE(resumed.code == 0);
    CHECK(resumed.out.find("\"runs_done\":2") != std::string::npos);
    CHECK(test::sql_scalar(db, "SELECT count(*) FROM campaign_run") == 6);
    CHECK(test::sql_scalar(db, "SELECT count(DISTINCT run_index) FROM campaign_run") == 6);
    fs::remove_all(d);
}

TEST_CASE("store: a database of a newer schema is refused, unchanged") {
    const fs::path d = test::fresh_temp_dir("store_newer");
    {
        SQLite::Database db((d / "new.db").string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        db.exec(slurp(source("tests/data/schema_v1.sql")));
        db.exec("PRAGMA user_version = 6");
    }
    for (const std::string& cmd :
         {" run --policy greedy --runs 1 --db new.db --scenario " + case1(),
          std::string(" merge out.db new.db")}) {
        const Outcome o = sh(exe() + cmd, d);
        INFO(cmd << "\nstderr: " << o.err);
        CHECK(o.code == 2);
        CHECK(o.err.find("schema version 6") != std::string::npos);
        CHECK(o.err.find("newer") != std::string::npos);
    }
    CHECK(test::sql_scalar(d / "new.db", "PRAGMA user_version") == 6);
    CHECK(test::sql_scalar(d / "new.db", "SELECT count(*) FROM run") == 0);
    fs::remove_all(d);
}

TEST_CASE("plugins: SEQALLOC_PLUGIN_PATH takes absolute folders only") {
    const fs::path d = test::fresh_temp_dir("store_plugin_rel");
    for (const std::string& env :
         {std::string("plugins"), std::string(SEQALLOC_TEST_PLUGIN_DIR) + ":./x"}) {
        const std::string pre = "SEQALLOC_PLUGIN_PATH='" + env + "' " + exe();
        for (const std::string& cmd :
             {std::string(" policies"),
              " run --policy greedy --runs 1 --db r.db --scenario " + case1()}) {
            const Outcome o = sh(pre + cmd, d);
            INFO(env << cmd << "\nstderr: " << o.err);
            CHECK(o.code == 2);
            CHECK(o.err.find("SEQALLOC_PLUGIN_PATH") != std::string::npos);
            CHECK(o.err.find("relative") != std::string::npos);
        }
    }
    CHECK(!fs::exists(d / "r.db"));
    // Empty entries are no folders (as before), and absolute ones work.
    const Outcome ok = sh("SEQALLOC_PLUGIN_PATH='::" + std::string(SEQALLOC_TEST_PLUGIN_DIR) +
                              "' " + exe() + " policies",
                          d);
    CHECK(ok.code == 0);
    fs::remove_all(d);
}

TEST_CASE("plugins: a plugin found on SEQALLOC_PLUGIN_PATH is named once and stored") {
    const fs::path d = test::fresh_temp_dir("store_plugin_note");
    fs::create_directories(d / "mine");
    fs::copy_file(builtin_plugin("greedy"), d / "mine" / "seqalloc_greedy.so");
    const std::string mine = fs::weakly_canonical(d / "mine" / "seqalloc_greedy.so").string();
    const std::string pre = "SEQALLOC_PLUGIN_PATH='" + (d / "mine").string() + "' " + exe();
    const std::string run = " run -q --db r.db --runs 2 --threads 2 --scenario " + case1();
    const std::string note = "note: policy greedy from " + mine + " (SEQALLOC_PLUGIN_PATH)\n";
    Outcome o = sh(pre + run + " --policy greedy", d);
    REQUIRE(o.code == 0);
    CHECK(o.err == note);
    // The rollout loads its base by name in every worker: still one note.
    o = sh(pre + run + " --policy rollout --base greedy", d);
    REQUIRE(o.code == 0);
    CHECK(o.err == note);
    const fs::path db = d / "r.db";
    CHECK(sql_text(db,
                   "SELECT group_concat(DISTINCT policy_path) FROM run WHERE policy = "
                   "'greedy'") == mine);
    CHECK(sql_text(db,
                   "SELECT group_concat(DISTINCT policy_path) FROM run WHERE policy = "
                   "'rollout'") == builtin_plugin("rollout"));
    // The build's own plugin folder, named by the variable too: no note.
    o = sh("SEQALLOC_PLUGIN_PATH='" + std::string(SEQALLOC_TEST_PLUGIN_DIR) + "' " + exe() + run +
               " --policy greedy",
           d);
    REQUIRE(o.code == 0);
    CHECK(o.err.empty());
    fs::remove_all(d);
}

TEST_CASE("campaign: a policy given as a path is found next to the campaign file") {
    const Campaign c =
        parse_campaign("[campaign]\npolicy = greedy, sub/mine.so, /abs/x.so\n", "/base", "t.ini");
    REQUIRE(c.points.size() == 3);
    CHECK(c.points[0].policy_resolved == "greedy");
    CHECK(c.points[1].policy == "sub/mine.so");  // the identity keeps it as written
    CHECK(c.points[1].policy_resolved == "/base/sub/mine.so");
    CHECK(c.points[2].policy_resolved == "/abs/x.so");
    const fs::path d = test::fresh_temp_dir("store_campaign_path");
    fs::create_directories(d / "camp" / "sub");
    fs::copy_file(builtin_plugin("greedy"), d / "camp" / "sub" / "mine.so");
    std::ofstream(d / "camp" / "c.ini")
        << fmt::format("[campaign]\nscenario = {}\npolicy = sub/mine.so\n", case1());
    const Outcome o = sh(exe() + " campaign camp/c.ini -q --db r.db", d);
    INFO("stderr: " << o.err);
    REQUIRE(o.code == 0);
    CHECK(sql_text(d / "r.db", "SELECT policy_path FROM run") ==
          fs::weakly_canonical(d / "camp" / "sub" / "mine.so").string());
    fs::remove_all(d);
}

namespace {

// Runs every statement of `sql` on `db`; per statement with a column `n`, the text columns of
// each row (its labels) and its n.
std::vector<std::vector<std::pair<std::string, long long>>> labelled_counts(
    sqlite3* db, const std::string& sql) {
    std::vector<std::vector<std::pair<std::string, long long>>> out;
    const char* at = sql.c_str();
    while (*at) {
        sqlite3_stmt* st = nullptr;
        const char* tail = nullptr;
        REQUIRE(sqlite3_prepare_v2(db, at, -1, &st, &tail) == SQLITE_OK);
        at = tail;
        if (!st) continue;  // trailing whitespace or comments
        int n_col = -1;
        for (int i = 0; i < sqlite3_column_count(st); ++i)
            if (std::string(sqlite3_column_name(st, i)) == "n") n_col = i;
        std::vector<std::pair<std::string, long long>> rows;
        int rc = 0;
        while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
            std::string labels;
            for (int i = 0; i < sqlite3_column_count(st); ++i)
                if (sqlite3_column_type(st, i) == SQLITE_TEXT)
                    labels += reinterpret_cast<const char*>(sqlite3_column_text(st, i)) +
                              std::string("|");
            rows.emplace_back(labels, n_col < 0 ? -1 : sqlite3_column_int64(st, n_col));
        }
        CHECK(rc == SQLITE_DONE);
        sqlite3_finalize(st);
        if (n_col >= 0) out.push_back(std::move(rows));
    }
    return out;
}

}  // namespace

TEST_CASE("queries: every query file gives one labelled row per configuration") {
    // Four configurations of greedy with 2, 3, 4 and 5 runs: ideal and chain, each with two
    // option texts. A row that pools two of them counts more runs than any one has.
    const fs::path d = test::fresh_temp_dir("store_queries");
    const std::string run = exe() + " run -q --db q.db --policy greedy --scenario " + case1();
    const std::string chain = " --comm chain --hop_delay 0.01 --loss_model bernoulli";
    REQUIRE(sh(run + " --runs 2", d).code == 0);
    // Other run numbers: `run` stores a run once (runs 0 and 1 again would be skipped).
    REQUIRE(sh(run + " --first-run 2 --runs 3", d).code == 0);
    REQUIRE(sh(run + chain + " --loss_rate 0.1 --runs 4", d).code == 0);
    REQUIRE(sh(run + chain + " --loss_rate 0.1 --first-run 4 --runs 5", d).code == 0);
    SQLite::Database db((d / "q.db").string(), SQLite::OPEN_READWRITE);
    REQUIRE(test::set_run_column(db, "policy_config", "variant=b", "campaign_id = 2") == 3);
    REQUIRE(test::set_run_column(db, "policy_config", "variant=b", "campaign_id = 4") == 5);
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(source("results/queries")))
        if (e.path().extension() == ".sql") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    REQUIRE(files.size() >= 7);
    std::size_t tables = 0;
    for (const auto& f : files) {
        INFO(f.filename().string());
        for (const auto& rows : labelled_counts(db.getHandle(), slurp(f))) {
            // No run here has failures or an optimum: those queries' rows are checked in
            // test_report.cpp.
            if ((f.filename() == "failure_table.sql" || f.filename() == "optimum_table.sql") &&
                rows.empty())
                continue;
            ++tables;
            std::map<std::string, std::set<long long>> by_label;
            std::set<long long> counts;
            for (const auto& [labels, n] : rows) {
                INFO(labels << " n = " << n);
                CHECK((n >= 2 && n <= 5));
                by_label[labels].insert(n);
                counts.insert(n);
            }
            CHECK(counts == std::set<long long>{2, 3, 4, 5});  // every configuration, apart
            for (const auto& [labels, ns] : by_label) {
                INFO("rows labelled " << labels);
                CHECK(ns.size() == 1);  // told apart by their labels
            }
        }
    }
    // All but campaign_progress.sql count runs as n; failure_table.sql and optimum_table.sql
    // have no rows here.
    CHECK(tables == files.size() - 3);
    fs::remove_all(d);
}
