// The CLI as a user meets it: documented errors (one line, exit 2, nothing written),
// the JSON summary, the stored rows, and determinism across two processes.
#include <SQLiteCpp/SQLiteCpp.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/rounding.hpp"
#include "cli_helpers.hpp"
#include "core/config/scenario_io.hpp"

namespace fs = std::filesystem;

namespace {
struct Outcome {
    int code = -1;
    std::string out, err;
};

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

const fs::path& scratch() {
    static const fs::path dir = seqalloc::test::fresh_temp_dir("seqalloc-cli-test");
    return dir;
}

Outcome cli(const std::string& args) {
    const std::string exe = seqalloc::test::seqalloc_exe();
    const fs::path out = scratch() / "out.txt", err = scratch() / "err.txt";
    const std::string cmd = "cd " + std::string(SEQALLOC_SOURCE_DIR) + " && " + exe + " " + args +
                            " >" + out.string() + " 2>" + err.string();
    const int status = std::system(cmd.c_str());
    Outcome o;
    o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = slurp(out);
    o.err = slurp(err);
    return o;
}

long count_rows(const fs::path& db, const char* table) {
    if (!fs::exists(db)) return 0;
    // A table, or a view of that name (schema 3's run, run_param, lower_bound, scalar).
    if (seqalloc::test::sql_scalar(db, std::string("SELECT count(*) FROM sqlite_master WHERE "
                                                   "type IN ('table', 'view') AND name = '") +
                                           table + "'") == 0)
        return 0;
    return static_cast<long>(
        seqalloc::test::sql_scalar(db, std::string("SELECT count(*) FROM ") + table));
}

int lines(const std::string& s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

const std::string kBroken = SEQALLOC_TEST_BROKEN_PLUGIN_DIR;
}  // namespace

TEST_CASE("bad input: one line naming the field, exit 2, nothing in the database") {
    struct Case {
        std::string args, must_name;
    };
    const Case cases[] = {
        {"--robots 1", "robots"},
        {"--robots -3", "robots"},
        {"--p_leak 1.5", "p_leak"},
        {"--alpha nan", "alpha"},
        {"--mu_low -1", "mu_low"},
        {"--segments 0", "segments"},
        {"--comm_range 10", "comm_range / segment_length"},
        {"--seed abc", "seed"},
        {"--runs 0", "runs"},
        {"--threads 0", "threads"},
        {"--scenario /nonexistent/x.ini", "--scenario"},
        {"--policy nosuch", "not found"},
        {"--policy /nonexistent/libx.so", "no such file"},
        {"--policy " + kBroken + "/test_plugin_no_entry.so", "no symbol"},
        {"--policy " + kBroken + "/test_plugin_bad_version.so", "API version"},
        {"--policy " + kBroken + "/seqalloc_throws.so --policy-opt fail_create=1", "cannot create"},
        {"--policy " + kBroken + "/seqalloc_throws.so", "failed in run"},
        {"--policy-opt nokey", "KEY=VALUE"},
        // Options are checked against the plugin's declaration before the policy exists.
        {"--policy-opt bogus=1", "policy option greedy.bogus: unknown"},
        {"--policy dqn --model nosuch.dqn --policy-opt epsilon=2",
         "dqn.epsilon = 2: must be a number in [0, 1]"},
        {"--policy dqn --model nosuch.dqn --policy-opt lr=0.1",
         "dqn.lr: unknown"},  // a trainer option
        {"--policy rollout --policy-opt samples=0",
         "rollout.samples = 0: must be an integer in [1, 1000]"},
        {"--policy rollout --policy-opt samples=2.5", "rollout.samples = 2.5"},
        {"--policy rollout --policy-opt extend=yes",
         "rollout.extend = yes: must be 0, 1, true or false"},
        {"--policy rollout --policy-opt score=fast", "one of reward, completion"},
        {"--policy rollout --policy-opt frob=1", "greedy.frob: unknown"},
        {"--policy rollout --policy-opt base.frob=1", "passed on by rollout"},
        {"--policy rollout --base dqn --model nosuch.dqn --policy-opt epsilon=9",
         "dqn.epsilon = 9"},
        {"--policy " + kBroken + "/seqalloc_throws.so --policy-opt after=-1", "throws.after = -1"},
        {"--policy " + kBroken + "/seqalloc_throws.so --policy-opt after=0x10",
         "throws.after = 0x10"},
        {"--frobnicate 3", "frobnicate"},
        {"--robot 7", "--robot"},  // abbreviations of --robots are not guessed
        {"stray", "positional"},   // a bare word is not silently dropped
    };
    for (const auto& c : cases) {
        const fs::path db = scratch() / "bad.db";
        fs::remove(db);
        std::string args = c.args;
        if (args.find("--policy ") == std::string::npos) args += " --policy greedy";
        if (args.find("--scenario") == std::string::npos) args += " --scenario scenarios/case1.ini";
        const Outcome o = cli("run " + args + " --runs 2 --db " + db.string());
        INFO("args: " << args << "\nstderr: " << o.err);
        CHECK(o.code == 2);
        CHECK(lines(o.err) == 1);
        CHECK(o.err.find(c.must_name) != std::string::npos);
        CHECK(o.out.empty());
        CHECK(count_rows(db, "run") == 0);
        CHECK(count_rows(db, "campaign") == 0);
    }
}

TEST_CASE("scenario files: unknown keys and bad values are named with the file") {
    const fs::path f = scratch() / "bad.ini";
    std::ofstream(f) << "segments = 100\nrobotz = 5\n";
    Outcome o = cli("bounds --scenario " + f.string());
    CHECK(o.code == 2);
    CHECK(o.err.find("robotz") != std::string::npos);
    std::ofstream(f) << "segments = 100\np_leak = 2\n";
    o = cli("bounds --scenario " + f.string());
    CHECK(o.code == 2);
    CHECK(o.err.find("p_leak") != std::string::npos);
    CHECK(o.err.find("[0, 1]") != std::string::npos);
    std::ofstream(f) << "robots = 3\nrobots = 4\n";
    o = cli("bounds --scenario " + f.string());
    CHECK(o.code == 2);
    CHECK(o.err.find("twice") != std::string::npos);
}

TEST_CASE("a flag on the command line overrides the scenario file") {
    const Outcome o = cli("bounds --scenario scenarios/case1.ini --robots 7 --json");
    REQUIRE(o.code == 0);
    const auto j = nlohmann::json::parse(o.out);
    CHECK(j["robots"] == 7);
    CHECK(j["greedy"].get<double>() == Approx(729.3).margin(0.05));
}

// One rounding rule for printed bounds (app/rounding.hpp): one decimal, half away from zero on
// the decimal value, whatever its binary representation.
TEST_CASE("printed bounds round half away from zero, and the docs quote what is printed") {
    using seqalloc::tenths;
    for (const auto& [v, text] :
         std::vector<std::pair<double, const char*>>{{1682.55, "1682.6"},
                                                     {0.05, "0.1"},
                                                     {0.15, "0.2"},
                                                     {0.25, "0.3"},
                                                     {2.65, "2.7"},
                                                     {-0.05, "-0.1"},
                                                     {-0.04, "0.0"},
                                                     {1502.5, "1502.5"},
                                                     {729.349, "729.3"},
                                                     {0.1 * 3 + 0.15, "0.5"},
                                                     {99999.95, "100000.0"}})
        CHECK(fmt::format("{:.1f}", tenths(v)) == text);
    // Case 1 with 2 robots: the DQN bound is 1682.55 (eq. 13), printed 1682.6 by bounds and
    // run, and so in docs/model.md.
    Outcome o = cli("bounds --scenario scenarios/case1.ini --robots 2 --json");
    REQUIRE(o.code == 0);
    const double dqn = nlohmann::json::parse(o.out)["dqn"].get<double>();
    CHECK(dqn == Approx(1682.55).margin(1e-9));
    o = cli("bounds --scenario scenarios/case1.ini --robots 2");
    REQUIRE(o.code == 0);
    CHECK(o.out.find("dqn     eq. (13)      1682.6") != std::string::npos);
    o = cli("run --scenario scenarios/case1.ini --robots 2 --runs 1 --policy greedy --db " +
            (scratch() / "round.db").string());
    REQUIRE(o.code == 0);
    CHECK(o.out.find("dqn 1682.6") != std::string::npos);
    CHECK(slurp(fs::path(SEQALLOC_SOURCE_DIR) / "docs/model.md").find("(1682.6 against 1502.6") !=
          std::string::npos);
}

TEST_CASE("bounds prints the failure bound only when the scenario has failures") {
    Outcome o = cli("bounds --scenario scenarios/case1.ini --json");
    REQUIRE(o.code == 0);
    CHECK(!nlohmann::json::parse(o.out).contains("failure"));
    o = cli("bounds --scenario scenarios/case1.ini");
    REQUIRE(o.code == 0);
    CHECK(o.out.find("failure") == std::string::npos);
    o = cli("bounds --scenario scenarios/case1.ini --mtbf 2000 --json");
    REQUIRE(o.code == 0);
    // -2000 ln((5 * 2000 - 2045.1) / (5 * 2300)), docs/model.md "A bound with failures"
    CHECK(nlohmann::json::parse(o.out)["failure"].get<double>() == Approx(737.118).margin(1e-3));
    o = cli("bounds --scenario scenarios/case1.ini --mtbf 250");
    REQUIRE(o.code == 0);
    CHECK(o.out.find("failure expected         inf") != std::string::npos);
    o = cli("bounds --scenario scenarios/case1.ini --mtbf 250 --json");
    const auto j = nlohmann::json::parse(o.out);
    CHECK(j["failure"].is_null());
    CHECK(j["failure_note"] == "the expected robot-time never covers the work");
    o = cli("bounds --scenario scenarios/case1.ini --mtbf 500 --repair 50 --failures 100:1");
    CHECK(o.out.find("n/a") != std::string::npos);
}

TEST_CASE("run --json prints the summary with the three bounds and stores every run") {
    const fs::path db = scratch() / "good.db";
    fs::remove(db);
    const Outcome o = cli(
        "run --scenario scenarios/case1.ini --policy greedy --runs 20 --json --db " + db.string());
    REQUIRE(o.code == 0);
    const auto j = nlohmann::json::parse(o.out);
    for (const char* k :
         {"policy", "robots", "runs", "mean", "sd", "min", "max", "bounds", "runs_per_second"})
        CHECK(j.contains(k));
    CHECK(j["policy"] == "greedy");
    CHECK(j["runs"] == 20);
    CHECK(j["bounds"]["greedy"].get<double>() == Approx(889.02));
    CHECK(j["bounds"]["dqn"].get<double>() == Approx(853.02));
    CHECK(j["min"].get<double>() <= j["mean"].get<double>());
    CHECK(count_rows(db, "run") == 20);
    // ideal, greedy, dqn and each run's own proven bound `instance`, never above its completion.
    CHECK(count_rows(db, "lower_bound") == 80);
    CHECK(j["instance"]["ratio_mean"].get<double>() > 1.0);
    CHECK(j["instance"]["bound_mean"].get<double>() == Approx(709.5).margin(5));
    // Every scenario key (13, and the 4 robot-failure keys), communication key (19), `streams`.
    CHECK(count_rows(db, "run_param") == 20 * (13 + 4 + 19 + 1));
    SQLite::Database d(db.string(), SQLite::OPEN_READONLY);
    CHECK(d.execAndGet("PRAGMA user_version").getInt() == 5);
    CHECK(d.execAndGet("SELECT n FROM summary").getInt() == 20);
    CHECK(d.execAndGet("SELECT mean FROM summary").getDouble() == Approx(j["mean"].get<double>()));
    CHECK(d.execAndGet("SELECT count(*) FROM run_vs_bound WHERE bound = 'ideal' AND ratio > 1")
              .getInt() == 20);
}

TEST_CASE("two processes with 1 and 2 threads store identical runs") {
    const fs::path a = scratch() / "a.db", b = scratch() / "b.db";
    fs::remove(a);
    fs::remove(b);
    REQUIRE(
        cli("run --scenario scenarios/case2.ini --policy greedy --runs 60 --threads 1 -q --db " +
            a.string())
            .code == 0);
    REQUIRE(
        cli("run --scenario scenarios/case2.ini --policy greedy --runs 60 --threads 2 -q --db " +
            b.string())
            .code == 0);
    SQLite::Database d(a.string(), SQLite::OPEN_READWRITE);
    d.exec("ATTACH DATABASE '" + b.string() + "' AS other");
    const char* diff =
        "SELECT count(*) FROM run x JOIN other.run y USING (run_number) "
        "WHERE x.trace_hash != y.trace_hash OR x.completion_time != y.completion_time OR "
        "x.wait_steps != y.wait_steps";
    CHECK(d.execAndGet(diff).getInt() == 0);
    CHECK(d.execAndGet("SELECT count(*) FROM run x JOIN other.run y USING (run_number)").getInt() ==
          60);
}

TEST_CASE("a campaign's policy options are checked against the declaration before anything runs") {
    const fs::path db = scratch() / "camp.db";
    for (const char* line : {"greedy.foo = 1", "rollout.samples = 0", "rollout.base.foo = 1"}) {
        fs::remove(db);
        const fs::path ini = scratch() / "camp.ini";
        std::ofstream(ini) << "[campaign]\nname = c\nscenario = " << SEQALLOC_SOURCE_DIR
                           << "/scenarios/case1.ini\npolicy = greedy, rollout\n"
                           << "replications = 1\nsegments = 20\n"
                           << line << "\n";
        const Outcome o = cli("campaign " + ini.string() + " --db " + db.string() + " -q");
        INFO(line << "\nstderr: " << o.err);
        CHECK(o.code == 2);
        CHECK(o.err.find("policy option") != std::string::npos);
        CHECK(count_rows(db, "run") == 0);
    }
}

TEST_CASE("train checks the trainer's options before it trains") {
    const fs::path out = scratch() / "never.dqn";
    for (const char* opt :
         {"lr=0", "gamma=1", "discount=sometimes", "batch=0", "bogus=1", "model=x"}) {
        const Outcome o =
            cli(std::string("train --policy dqn --scenario scenarios/case1.ini --no-store --out ") +
                out.string() + " --policy-opt " + opt);
        INFO(opt << "\nstderr: " << o.err);
        CHECK(o.code == 2);
        CHECK(o.err.find("policy option dqn.") != std::string::npos);
        CHECK(!fs::exists(out));
    }
}

TEST_CASE("train checks --out, the behaviour policy's options and --db before it trains") {
    const fs::path d = scratch() / "train-out";
    fs::create_directories(d);
    const std::string base =
        "train --policy dqn --scenario scenarios/case1.ini --experiences 300 --updates 50 -q ";
    struct Case {
        std::string args, says;
    } cases[] = {
        {"--no-store --out " + d.string(), "is a folder"},
        {"--no-store --out /proc/none/m.dqn", "the folder /proc/none does not exist"},
        {"--no-store --out " + (d / "sub" / "m.dqn").string(), "does not exist"},
        {"--no-store --out " + (d / "m.dqn").string() + " --from-policy rollout --from-opt bogus=1",
         "greedy.bogus"},
        {"--no-store --out " + (d / "m.dqn").string() + " --from-policy greedy --from-opt bogus=1",
         "greedy.bogus"},
        {"--db " + d.string() + " --out " + (d / "m.dqn").string(), "--db"},
    };
    for (const Case& c : cases) {
        const Outcome o = cli(base + c.args);
        INFO(c.args << "\nstderr: " << o.err);
        CHECK(o.code == 2);
        CHECK(o.err.find(c.says) != std::string::npos);
        CHECK(!fs::exists(d / "m.dqn"));
        CHECK(!fs::exists(d / "m.dqn.partial"));
    }
    CHECK(!fs::exists(d / "sub"));  // the folder of --out is not created
    // A good run leaves the model and no partial file.
    fs::create_directories(d / "sub");
    // The default preset end to end (its improve round creates the rollout through the CLI's
    // host), with few selection runs.
    const Outcome ok =
        cli(base + "--no-store --policy-opt eval_runs=2 --out " + (d / "sub" / "m.dqn").string());
    CHECK(ok.code == 0);
    CHECK(fs::exists(d / "sub" / "m.dqn"));
    CHECK(!fs::exists(d / "sub" / "m.dqn.partial"));
    fs::remove_all(d);
}

TEST_CASE("a rollout whose base policy's model is missing is refused before anything runs") {
    const fs::path d = scratch() / "base-model";
    fs::create_directories(d);
    const fs::path db = d / "r.db";
    const Outcome run =
        cli("run --scenario scenarios/case1.ini --policy rollout --base dqn --model " +
            (d / "none.dqn").string() + " --runs 2 --db " + db.string());
    INFO("stderr: " << run.err);
    CHECK(run.code == 2);
    CHECK(run.err.find("none.dqn") != std::string::npos);
    CHECK(run.err.find("failed in run") == std::string::npos);  // found before, not in a run
    CHECK(!fs::exists(db));
    // In a campaign, an optional one is skipped with a note; the others run.
    std::ofstream(d / "k.ini")
        << "[campaign]\nname = k\nscenario = " << SEQALLOC_SOURCE_DIR
        << "/scenarios/case1.ini\npolicy = greedy, rollout?\n"
           "rollout.base = dqn\nrollout.model = none.dqn\nreplications = 2\n";
    const Outcome camp = cli("campaign " + (d / "k.ini").string() + " --db " + db.string() + " -q");
    INFO("stderr: " << camp.err);
    CHECK(camp.code == 0);
    CHECK(camp.err.find("optional policy skipped: rollout") != std::string::npos);
    CHECK(count_rows(db, "run") == 2);
    fs::remove_all(d);
}

TEST_CASE("policies --policy NAME lists the declared options") {
    const Outcome d = cli("policies --policy dqn");
    CHECK(d.code == 0);
    CHECK(d.out.find("epsilon") != std::string::npos);
    CHECK(d.out.find("a number in [0, 1]") != std::string::npos);
    CHECK(d.out.find("experiences") != std::string::npos);
    const Outcome g = cli("policies --policy greedy --json");
    CHECK(g.code == 0);
    const auto j = nlohmann::json::parse(g.out);
    CHECK(j["name"] == "greedy");
    CHECK(j["declares_options"] == true);
    CHECK(j["options"].empty());
    CHECK(cli("policies --policy nosuch").code == 2);
}

TEST_CASE(
    "a plugin built before option declarations loads, and its options pass unchecked with a "
    "warning") {
    const std::string plugin = kBroken + "/test_plugin_old_abi.so";
    const Outcome o =
        cli("run --scenario scenarios/case1.ini --segments 30 --runs 1 --no-store --policy " +
            plugin + " --policy-opt anything=1");
    INFO(o.err);
    CHECK(o.code == 0);
    CHECK(o.err.find("declares no options") != std::string::npos);
    CHECK(cli("policies --policy " + plugin).out.find("declares no options") != std::string::npos);
}

TEST_CASE("every command has --help and policies lists greedy") {
    for (const char* c : {"run", "bounds", "policies", "keys"}) {
        const Outcome o = cli(std::string(c) + " --help");
        CHECK(o.code == 0);
        CHECK(o.out.find("usage: seqalloc") != std::string::npos);
    }
    CHECK(cli("--help").code == 0);
    CHECK(cli("nonsense").code == 2);
    const Outcome p = cli("policies");
    CHECK(p.code == 0);
    CHECK(p.out.find("greedy") != std::string::npos);
    const Outcome k = cli("keys --comm");
    CHECK(k.code == 0);
    CHECK(k.out == seqalloc::comm_keys_markdown());
}

TEST_CASE("the command list, --version and the exit codes are there for every command") {
    Outcome o = cli("bogus");
    CHECK(o.code == 2);
    for (const char* c : {"run", "bounds", "policies", "train", "campaign", "merge", "report"}) {
        INFO(c);
        CHECK(o.err.find(c) != std::string::npos);
        const Outcome h = cli(std::string(c) + " --help");
        CHECK(h.code == 0);
        CHECK(h.out.find("exit codes") != std::string::npos);
    }
    o = cli("run --version");
    CHECK(o.code == 0);
    CHECK(o.out.rfind("seqalloc ", 0) == 0);
}

TEST_CASE("a foreign SQLite file is refused unchanged; a dry run writes nothing") {
    const fs::path d = scratch() / "foreign";
    fs::create_directories(d);
    const fs::path f = d / "other.db";
    fs::remove(f);
    {
        SQLite::Database db(f.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        db.exec("CREATE TABLE notes (x TEXT); INSERT INTO notes VALUES ('mine')");
    }
    const auto before = fs::file_size(f);
    const Outcome o =
        cli("run --scenario scenarios/case1.ini --policy greedy --runs 2 --db " + f.string());
    CHECK(o.code == 2);
    CHECK(o.err.find("not a seqalloc results database") != std::string::npos);
    CHECK(fs::file_size(f) == before);
    {
        SQLite::Database db(f.string(), SQLite::OPEN_READONLY);
        CHECK(db.execAndGet("PRAGMA journal_mode").getString() == "delete");  // not switched to WAL
    }
    // A dry run against an existing, still empty results file adds no schema to it.
    const fs::path empty = d / "empty.db";
    fs::remove(empty);
    std::ofstream(empty).close();
    const fs::path ini = d / "c.ini";
    std::ofstream(ini) << "[campaign]\nname = dry\nscenario = " << SEQALLOC_SOURCE_DIR
                       << "/scenarios/case1.ini\npolicy = greedy\nreplications = 3\n";
    const Outcome dry = cli("campaign " + ini.string() + " --dry-run --db " + empty.string());
    INFO(dry.err);
    CHECK(dry.code == 0);
    CHECK(fs::file_size(empty) == 0);
    // --mpi --dry-run is a dry run too: it ran the campaign (and made the database) once.
    const fs::path none = d / "mpi_dry.db";
    fs::remove(none);
    const Outcome mpi = cli("campaign " + ini.string() + " --mpi --dry-run --db " + none.string());
    INFO(mpi.out << mpi.err);
    CHECK(mpi.code == 0);
    CHECK(mpi.out.find("3 runs in shard 0/1 (0 already stored") != std::string::npos);
    CHECK(!fs::exists(none));
}

TEST_CASE("run: when no run finishes the exit code says so, with how the runs ended") {
    const fs::path db = scratch() / "idle.db";
    fs::remove(db);
    const Outcome o = cli("run --scenario scenarios/case1.ini --segments 20 --policy " + kBroken +
                          "/seqalloc_idle.so --runs 3 --json --db " + db.string());
    INFO(o.err);
    CHECK(o.code == 1);
    CHECK(o.err.find("no run finished: 3 timed out") != std::string::npos);
    const auto j = nlohmann::json::parse(o.out);
    CHECK(j["runs_by_status"]["timeout"] == 3);
    CHECK(j["mean"].is_null());
    CHECK(count_rows(db, "run") == 3);  // stored, with their status, for inspection
}

TEST_CASE("run: a policy failing in its first run leaves no database file behind") {
    const fs::path db = scratch() / "first_fail.db";
    fs::remove(db);
    const Outcome o = cli("run --scenario scenarios/case1.ini --policy " + kBroken +
                          "/seqalloc_throws.so --policy-opt after=1 --runs 5 --db " + db.string());
    CHECK(o.code != 0);
    CHECK(!fs::exists(db));
}

TEST_CASE("run: two runs on one database at once both store everything") {
    const fs::path db = scratch() / "two_runs.db";
    fs::remove(db);
    const std::string cmd =
        seqalloc::test::seqalloc_exe() + " run --scenario " + std::string(SEQALLOC_SOURCE_DIR) +
        "/scenarios/case1.ini --policy greedy --segments 60 --runs 20000 -q --db " + db.string() +
        " >/dev/null 2>&1";
    // Both at once: the first in the background, the second in the foreground; either
    // failing fails.
    const int rc =
        std::system((cmd + " & p=$!; " + cmd + "; b=$?; wait $p; a=$?; exit $((a | b))").c_str());
    CHECK(WIFEXITED(rc));
    CHECK(WEXITSTATUS(rc) == 0);
    // The same runs: each stored once (the second writer finds them under the write lock).
    CHECK(count_rows(db, "run") == 20000);
    CHECK(seqalloc::test::sql_scalar(db, "SELECT count(DISTINCT run_number) FROM run") == 20000);
    CHECK(count_rows(db, "campaign") >= 1);
}

TEST_CASE("the training log prints mean completion times with one decimal") {
    const fs::path out = scratch() / "log.dqn";
    const Outcome o =
        cli("train --policy dqn --preset paper --scenario scenarios/case1.ini --experiences 300 "
            "--updates 20 --no-store --out " +
            out.string());
    INFO("stderr: " << o.err);
    CHECK(o.code == 0);
    const std::size_t at = o.err.find("greedy mean ");
    REQUIRE(at != std::string::npos);
    const std::string rest = o.err.substr(at + 12, o.err.find(' ', at + 12) - at - 12);
    CHECK(rest.find('.') == rest.size() - 2);  // "831.2", not "831.200000"
    fs::remove(out);
}

TEST_CASE("run: with failures on the summary names failed runs and the failure figures") {
    // mtbf = 1e9 steps: failures on, none expected in runs of ~200 steps.
    const std::string args =
        "run --scenario scenarios/case1.ini --segments 60 --policy greedy --runs 3 --no-store";
    const Outcome text = cli(args + " --mtbf 1e9");
    REQUIRE(text.code == 0);
    CHECK(text.out.find("(3 ok runs)\n") != std::string::npos);
    CHECK(text.out.find("\n  failures          0.00 a run (0.00 repaired), 0.00 tasks lost, 0.0 "
                        "work steps lost, 0.00 splits, 0.0 split steps (means over all 3 "
                        "runs)\n") != std::string::npos);
    const auto on = nlohmann::json::parse(cli(args + " --mtbf 1e9 --json").out);
    CHECK(on["runs_by_status"]["failed"] == 0);
    CHECK(on["failure"]["runs"] == 3);
    CHECK(on["failure"]["failures_mean"] == 0.0);
    CHECK(on["failure"]["split_duration_mean"].is_null());  // no split
    CHECK(on["bounds"].contains("failure"));
    // Without failures: the keys and lines of before, nothing more.
    const Outcome plain = cli(args);
    REQUIRE(plain.code == 0);
    CHECK(plain.out.find("ok runs") == std::string::npos);
    CHECK(plain.out.find("failures") == std::string::npos);
    const auto off = nlohmann::json::parse(cli(args + " --json").out);
    CHECK(!off["runs_by_status"].contains("failed"));
    CHECK(!off.contains("failure"));
    CHECK(!off["bounds"].contains("failure"));
    CHECK(off["runs_by_status"].size() == 3);
}

namespace {
// SHA-256-free fingerprint of a file's bytes: its whole content.
std::string bytes_of(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// A results database of `runs` greedy runs at `path` (WAL, closed: no -wal or -shm left).
void make_db(const fs::path& path, int runs, const std::string& extra = "") {
    fs::remove(path);
    const Outcome o =
        cli("run --scenario scenarios/case1.ini --policy greedy --segments 60 -q "
            "--runs " +
            std::to_string(runs) + " " + extra + " --db " + path.string());
    REQUIRE(o.code == 0);
}
}  // namespace

TEST_CASE("no command writes over a file it reads: the database, another name of it, its -wal") {
    const fs::path d = scratch() / "over";
    fs::remove_all(d);
    fs::create_directories(d);
    const fs::path db = d / "d.db";
    make_db(db, 3);
    fs::create_symlink("d.db", d / "l.db");
    const std::string before = bytes_of(db);
    const std::string in = db.string(), link = (d / "l.db").string();
    struct Try {
        std::string args, names;  // the command, and what its one line must name
    };
    const std::vector<Try> tries = {
        {"export --db " + in + " --out " + in, "--db " + in},
        {"export --db " + in + " --out " + d.string() + "/./d.db", "--db " + in},
        {"export --db " + in + " --out " + link, "--db " + in},
        {"export --db " + link + " --out " + in + "-wal", "--db " + link},
        {"merge " + in + " " + in, "IN.db " + in},
        {"merge " + link + " " + in, "IN.db " + in},
        {"merge " + in + "-wal " + link, "IN.db " + link},
        {"report --db " + in + " --out " + in, "--db " + in},
        {"train --policy dqn --scenario scenarios/case1.ini --experiences 300 --updates 50 -q "
         "--out " +
             in + " --db " + link,
         "--db " + link},
    };
    for (const auto& t : tries) {
        const Outcome o = cli(t.args);
        INFO(t.args << "\n" << o.err);
        CHECK(o.code == 2);
        CHECK(lines(o.err) == 1);
        CHECK(o.err.find(t.names) != std::string::npos);
        CHECK(o.err.find("would write over") != std::string::npos);
        CHECK(bytes_of(db) == before);
        CHECK(count_rows(db, "run") == 3);
    }
    // train --out x --db x wrote the model, then failed: now nothing is written.
    const fs::path x = d / "x";
    const Outcome o =
        cli("train --policy dqn --scenario scenarios/case1.ini --experiences 300 --updates 50 -q "
            "--out " +
            x.string() + " --db " + x.string());
    CHECK(o.code == 2);
    CHECK(!fs::exists(x));
    CHECK(!fs::exists(x.string() + ".partial"));
    CHECK(count_rows(db, "run") == 3);
}

TEST_CASE("run skips the runs the database holds; --again stores them again as attempt 2") {
    const fs::path db = scratch() / "again.db";
    fs::remove(db);
    const std::string run =
        "run --scenario scenarios/case1.ini --policy greedy --segments 60 -q --db " + db.string();
    REQUIRE(cli(run + " --runs 20").code == 0);
    const Outcome twice = cli(run + " --runs 20");
    CHECK(twice.code == 0);
    CHECK(twice.out.find("all 20 stored") != std::string::npos);
    CHECK(count_rows(db, "run") == 20);
    CHECK(seqalloc::test::sql_scalar(db, "SELECT n FROM summary") == 20);
    // 10 more: only those run; the summary printed is over them and says so.
    const Outcome more = cli(run + " --runs 30 --json");
    REQUIRE(more.code == 0);
    const auto j = nlohmann::json::parse(more.out);
    CHECK(j["runs"] == 10);
    CHECK(j["runs_skipped"] == 20);
    CHECK(j["runs_by_status"]["ok"] == 10);
    CHECK(count_rows(db, "run") == 30);
    CHECK(seqalloc::test::sql_scalar(db, "SELECT count(DISTINCT run_number) FROM run") == 30);
    // Run numbers between stored ones are found: 25..34 has 5 stored, 5 new.
    const auto mid = nlohmann::json::parse(cli(run + " --first-run 25 --runs 10 --json").out);
    CHECK(mid["runs"] == 5);
    CHECK(mid["runs_skipped"] == 5);
    CHECK(seqalloc::test::sql_scalar(db, "SELECT max(run_number) FROM run") == 34);
    // --again: stored again, told apart by the scalar attempt.
    REQUIRE(cli(run + " --runs 5 --again").code == 0);
    CHECK(count_rows(db, "run") == 40);
    CHECK(seqalloc::test::sql_scalar(
              db, "SELECT count(*) FROM scalar WHERE name = 'attempt' AND value = 2") == 5);
    CHECK(seqalloc::test::sql_scalar(
              db,
              "SELECT count(*) FROM run r JOIN scalar a ON a.run_id = r.run_id AND a.name = "
              "'attempt' WHERE r.run_number < 5") == 5);
    // Another policy configuration is another run.
    REQUIRE(cli(run + " --runs 3 --robots 4").code == 0);
    CHECK(count_rows(db, "run") == 43);
    REQUIRE(cli(run + " --runs 3 --seed 9").code == 0);  // the seed is not in the scenario hash
    CHECK(count_rows(db, "run") == 46);
}

TEST_CASE("a damaged database is refused with exit 3 naming it, by every command") {
    const fs::path d = scratch() / "damaged";
    fs::remove_all(d);
    fs::create_directories(d);
    const fs::path db = d / "bad.db";
    make_db(db, 3000);
    {
        // Pages in the middle of the file overwritten (the header and the schema intact).
        std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
        const auto size = static_cast<long>(fs::file_size(db));
        f.seekp(size / 2 / 4096 * 4096);
        const std::string junk(3 * 4096, '\x5a');
        f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
    }
    {
        SQLite::Database c(db.string(), SQLite::OPEN_READONLY);
        REQUIRE(c.execAndGet("PRAGMA integrity_check").getString() != "ok");
    }
    const std::string p = db.string(), model = (d / "m.dqn").string();
    for (const std::string& args :
         {"export --db " + p + " --out " + (d / "e.csv").string(),
          "report --db " + p + " --out " + (d / "figs").string(),
          "merge " + (d / "m.db").string() + " " + p,
          "run --scenario scenarios/case1.ini --policy greedy --runs 2 --db " + p,
          "train --policy dqn --scenario scenarios/case1.ini --experiences 300 --updates 50 -q "
          "--out " +
              model + " --db " + p}) {
        const Outcome o = cli(args);
        INFO(args << "\n" << o.err);
        CHECK(o.code == 3);
        CHECK(lines(o.err) == 1);
        CHECK(o.err.find(p) != std::string::npos);
    }
    CHECK(!fs::exists(model));
    CHECK(!fs::exists(d / "e.csv"));
    CHECK(!fs::exists(d / "m.db"));
}

TEST_CASE("exit codes: a model for another k is bad input; export --out FOLDER leaves nothing") {
    const fs::path d = scratch() / "codes";
    fs::remove_all(d);
    fs::create_directories(d);
    const std::string model = (d / "k4.dqn").string();
    REQUIRE(cli("train --policy dqn --scenario scenarios/case1.ini --experiences 300 --updates 50 "
                "-q --no-store --out " +
                model)
                .code == 0);
    for (const std::string& policy :
         {"dqn --model " + model, "rollout --base greedy --policy-opt value=" + model}) {
        const Outcome o =
            cli("run --scenario scenarios/case1.ini --comm_range 9 --runs 2 "
                "--no-store --policy " +
                policy);
        INFO(o.err);
        CHECK(o.code == 2);
        CHECK(o.err.find("trained for k") != std::string::npos);
        CHECK(o.err.find("internal failure") == std::string::npos);
    }
    const fs::path db = d / "r.db";
    make_db(db, 2);
    const fs::path folder = d / "folder";
    fs::create_directories(folder);
    const Outcome o = cli("export --db " + db.string() + " --out " + folder.string());
    CHECK(o.code == 2);
    CHECK(!fs::exists(folder.string() + ".partial"));
    const Outcome ext =
        cli("export --db " + db.string() + " --out - --where \"load_extension('x')\"");
    CHECK(ext.code == 2);
    CHECK(ext.err.find("load_extension") != std::string::npos);
}

TEST_CASE("merge waits for another writer (the busy timeout), and a failed merge leaves no OUT") {
    const fs::path d = scratch() / "merge_wait";
    fs::remove_all(d);
    fs::create_directories(d);
    const fs::path in = d / "in.db", out = d / "out.db";
    make_db(in, 3);
    make_db(out, 2, "--seed 7");
    {
        // Another process (this one) holds the write lock for a second while merge starts.
        SQLite::Database w(out.string(), SQLite::OPEN_READWRITE);
        w.exec("BEGIN IMMEDIATE");
        const std::string rc = (d / "rc").string();
        const std::string cmd = "(" + seqalloc::test::seqalloc_exe() + " merge " + out.string() +
                                " " + in.string() + " >/dev/null 2>" + (d / "err").string() +
                                "; echo $? > " + rc + ".tmp && mv " + rc + ".tmp " + rc + ") &";
        REQUIRE(std::system(cmd.c_str()) == 0);
        ::sleep(1);
        w.exec("COMMIT");
    }
    for (int i = 0; i < 300 && !fs::exists(d / "rc"); ++i) ::usleep(100000);
    INFO(slurp(d / "err"));
    CHECK(slurp(d / "rc") == "0\n");
    CHECK(count_rows(out, "run") == 5);
    // An input missing a table: refused before OUT is made.
    const fs::path broken = d / "broken.db";
    make_db(broken, 2);
    {
        SQLite::Database b(broken.string(), SQLite::OPEN_READWRITE);
        b.exec("DROP VIEW lower_bound");
    }
    const fs::path fresh = d / "fresh.db";
    const Outcome o = cli("merge " + fresh.string() + " " + broken.string());
    CHECK(o.code == 2);
    CHECK(!fs::exists(fresh));
    CHECK(!fs::exists(fresh.string() + "-wal"));
}

TEST_CASE("a database in a folder the user cannot write is read; a read-only one is exit 3") {
    // As root every folder is writable: the commands run as the user nobody (setpriv).
    if (::geteuid() != 0 || std::system("setpriv --version >/dev/null 2>&1") != 0) {
        WARN("not root or no setpriv: the read-only cases are not run");
        return;
    }
    const fs::path d = scratch() / "readonly";
    fs::remove_all(d);
    fs::create_directories(d / "ro");
    fs::create_directories(d / "mine");
    fs::permissions(scratch(), fs::perms::owner_all | fs::perms::group_read |
                                   fs::perms::group_exec | fs::perms::others_read |
                                   fs::perms::others_exec);
    REQUIRE(::chown((d / "mine").c_str(), 65534, 65534) == 0);
    const fs::path db = d / "ro" / "w.db";
    make_db(db, 3);  // WAL mode, closed: no -shm, and nobody cannot make one in ro/
    const std::string header = bytes_of(db).substr(0, 20);
    REQUIRE(header[18] == 2);  // WAL mode (read from the header: a reader would leave a -shm)
    REQUIRE(!fs::exists(db.string() + "-shm"));
    const std::string as_nobody = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
    const std::string mine = (d / "mine").string(), p = db.string();
    const auto run_as = [&](const std::string& args) {
        const std::string cmd = "cd " + std::string(SEQALLOC_SOURCE_DIR) + " && " + as_nobody +
                                seqalloc::test::seqalloc_exe() + " " + args + " >" + mine +
                                "/out.txt 2>" + mine + "/err.txt";
        const int status = std::system(cmd.c_str());
        Outcome o;
        o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        o.err = slurp(mine + "/err.txt");
        return o;
    };
    const Outcome e = run_as("export --db " + p + " --out " + mine + "/e.csv");
    INFO(e.err);
    CHECK(e.code == 0);
    CHECK(lines(slurp(mine + "/e.csv")) == 4);
    const Outcome m = run_as("merge " + mine + "/m.db " + p);
    INFO(m.err);
    CHECK(m.code == 0);
    CHECK(count_rows(mine + "/m.db", "run") == 3);
    const Outcome r = run_as("report --db " + p + " --out " + mine + "/figs");
    INFO(r.err);
    CHECK(r.code != 3);
    CHECK(fs::exists(mine + "/figs/report.md"));
    // Writing a database one cannot write is a database error (3), not bad input (2).
    const Outcome w =
        run_as("run --scenario scenarios/case1.ini --policy greedy --runs 2 --db " + p);
    INFO(w.err);
    CHECK(w.code == 3);
    CHECK(lines(w.err) == 1);
    CHECK(count_rows(db, "run") == 3);
}

TEST_CASE("optimum stores a run once, as run does") {
    const fs::path db = scratch() / "optimum_once.db";
    fs::remove(db);
    const std::string opt =
        "optimum --scenario scenarios/optimum/case1_small.ini --segments 6 "
        "--runs 2 -q --json --db " +
        db.string();
    REQUIRE(cli(opt).code == 0);
    const Outcome again = cli(opt);
    REQUIRE(again.code == 0);
    CHECK(nlohmann::json::parse(again.out)["runs_skipped"] == 2);
    CHECK(count_rows(db, "run") == 2);
}
