// Campaigns: sweep expansion, shard partition, and — through the real CLI —
// merge equality, resume after SIGKILL, and the report's figures.
#include <SQLiteCpp/SQLiteCpp.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "app/rounding.hpp"
#include "cli_helpers.hpp"
#include "core/campaign/campaign.hpp"
#include "core/config/sha256.hpp"

using namespace seqalloc;
namespace fs = std::filesystem;

namespace {
std::string cli() {
    REQUIRE(std::getenv("SEQALLOC_BUILD_DIR") != nullptr);
    return test::seqalloc_exe();
}
std::string case_file(const char* name) {
    return std::string(SEQALLOC_SOURCE_DIR) + "/scenarios/" + name;
}

fs::path temp_dir(const std::string& tag) {
    return test::fresh_temp_dir("seqalloc_camp_" + tag);
}
void write(const fs::path& p, const std::string& text) {
    std::ofstream(p) << text;
}
int sh(const std::string& cmd) {
    const int rc = std::system((cmd + " >/dev/null 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
// run_key -> (completion, wait, trace hash, events) of every campaign run in a database.
using Rows = std::map<std::string, std::tuple<double, double, std::string, long long>>;
Rows rows(const fs::path& db, std::size_t* count = nullptr) {
    SQLite::Database d(db.string(), SQLite::OPEN_READONLY);
    SQLite::Statement q(d,
                        "SELECT l.run_key, r.completion_time, r.wait_steps, r.trace_hash, r.events "
                        "FROM campaign_run l "
                        "JOIN run r USING (run_id)");
    Rows out;
    std::size_t n = 0;
    while (q.executeStep()) {
        ++n;
        out[q.getColumn(0).getString()] = {q.getColumn(1).getDouble(), q.getColumn(2).getDouble(),
                                           q.getColumn(3).getString(), q.getColumn(4).getInt64()};
    }
    if (count) *count = n;
    return out;
}
}  // namespace

TEST_CASE("campaign: a key hashed from a saved prefix state is the identity's SHA-256") {
    // Prefixes around SHA-256's 64-byte blocks, suffixes empty to longer than a block.
    for (std::size_t n : {0, 1, 55, 63, 64, 65, 127, 128, 400}) {
        const std::string prefix(n, 'p');
        const Sha256Prefix state(prefix);
        for (const std::string& suffix :
             {std::string(), std::string("run=7\n"), std::string(70, 's')}) {
            INFO(n << " + " << suffix.size());
            CHECK(state.hex(suffix) == sha256_hex(prefix + suffix));
            CHECK(state.hex(suffix) == sha256_hex(prefix + suffix));  // the state is kept
        }
    }
    // From several threads at once, one state.
    const Sha256Prefix state(std::string(300, 'q'));
    std::vector<std::thread> threads;
    std::vector<int> wrong(4, 0);
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            for (int i = 0; i < 500; ++i) {
                const std::string suffix = "run=" + std::to_string(t * 1000 + i) + "\n";
                wrong[t] += state.hex(suffix) != sha256_hex(std::string(300, 'q') + suffix);
            }
        });
    for (auto& th : threads) th.join();
    CHECK(wrong == std::vector<int>(4, 0));
}

TEST_CASE("campaign: lists and ranges expand in file order, replications innermost") {
    const Campaign c = parse_campaign(
        "[campaign]\nname = t\npolicy = greedy\nrobots = 3..5\nalpha = 0.2, 0.02\n"
        "replications = 2\nseed = 7\n",
        "", "t.ini");
    CHECK(c.name == "t");
    REQUIRE(c.points.size() == 6);
    REQUIRE(c.runs.size() == 12);
    CHECK(c.points[0].scenario.model.robots == 3);
    CHECK(c.points[0].scenario.model.alpha == 0.2);
    CHECK(c.points[1].scenario.model.alpha == 0.02);
    CHECK(c.points[5].scenario.model.robots == 5);
    CHECK(c.points[0].scenario.seed == 7);
    CHECK(c.runs[0].run_number == 0);
    CHECK(c.runs[1].run_number == 1);
    CHECK(c.runs[1].point == 0);
    CHECK(c.runs[2].point == 1);
    std::set<std::string> keys;
    for (const auto& r : c.runs) keys.insert(r.key);
    CHECK(keys.size() == 12);
    // Same text, same expansion.
    const Campaign again = parse_campaign(c.text, "", "t.ini");
    for (std::size_t i = 0; i < c.runs.size(); ++i) CHECK(again.runs[i].key == c.runs[i].key);
    CHECK(expand_values("robots", "3..5, 9") == std::vector<std::string>{"3", "4", "5", "9"});
    CHECK(expand_values("m", "../a.bin") == std::vector<std::string>{"../a.bin"});
}

TEST_CASE(
    "campaign: runs are made when read; an overlap of run numbers is dropped, the rest kept") {
    // [b] asks for runs 3..7 of [a]'s point (runs 0..4): 3 and 4 are dropped, 5..7 kept.
    const Campaign c = parse_campaign(
        "[campaign]\nname = o\npolicy = greedy\n[a]\nreplications = 5\n[b]\nfirst_run = 3\n"
        "replications = 5\n[c]\nrobots = 7\nreplications = 2\n",
        "", "o.ini");
    REQUIRE(c.runs.size() == 10);
    CHECK(c.duplicates_dropped == 2);
    REQUIRE(c.points.size() == 3);  // [b]'s point has runs of its own
    CHECK(c.points[1].experiment == "b");
    std::vector<std::uint64_t> numbers;
    std::set<std::string> keys;
    for (const CampaignRun r : c.runs) {
        CHECK(r.index == numbers.size());
        CHECK(r.key == sha256_hex(run_identity(c.points[r.point], r.run_number)));
        CHECK(c.runs.locate(r.index).run_number == r.run_number);
        numbers.push_back(r.run_number);
        keys.insert(r.key);
    }
    CHECK(numbers == std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5, 6, 7, 0, 1});
    CHECK(keys.size() == 10);
    CHECK(c.runs[4].point == 0);
    CHECK(c.runs[5].point == 1);
    CHECK(c.runs[9].point == 2);
    // Ten million replications: one segment, nothing per run.
    const Campaign big = parse_campaign(
        "[campaign]\nname = big\npolicy = greedy\nreplications = 10000000\n", "", "big.ini");
    REQUIRE(big.runs.size() == 10'000'000);
    CHECK(big.runs.back().run_number == 9'999'999);
    CHECK(big.runs[1234567].key == sha256_hex(run_identity(big.points[0], 1234567)));
}

TEST_CASE(
    "campaign: experiments inherit [campaign], shared runs are stored once, errors name the line") {
    const Campaign c = parse_campaign(
        "[campaign]\nname = e\npolicy = greedy, dqn?\ndqn.model = m.bin\nreplications = 3\n"
        "[a]\nrobots = 5\n[b]\nrobots = 5, 6\npolicy = greedy\n",
        "/base", "e.ini");
    // a: greedy@5, dqn@5 (3 runs each); b: greedy@5 (same as a's: dropped), greedy@6.
    CHECK(c.runs.size() == 9);
    CHECK(c.duplicates_dropped == 3);
    REQUIRE(c.points.size() == 3);
    CHECK(c.points[1].policy == "dqn");
    CHECK(c.points[1].policy_optional);
    CHECK(c.points[1].policy_config_text == "model=m.bin");
    CHECK(c.points[1].policy_options_resolved[0].second == "/base/m.bin");
    CHECK(c.points[0].policy_config_text.empty());
    CHECK(c.points[2].experiment == "b");
    REQUIRE_THROWS_WITH(parse_campaign("policy = greedy\nrobts = 5\n", "", "x.ini"),
                        Catch::Contains("line 2") && Catch::Contains("robts"));
    REQUIRE_THROWS_WITH(parse_campaign("policy = greedy\nrobots = 1\n", "", "x.ini"),
                        Catch::Contains("robots"));
    REQUIRE_THROWS_WITH(parse_campaign("policy = greedy\nrobots = 5..3\n", "", "x.ini"),
                        Catch::Contains("lo..hi"));
    REQUIRE_THROWS_WITH(parse_campaign("robots = 5\n", "", "x.ini"), Catch::Contains("policy"));
}

TEST_CASE("campaign: every run is in exactly one shard") {
    const Campaign c =
        parse_campaign("policy = greedy\nrobots = 2..8\nreplications = 5\n", "", "s.ini");
    REQUIRE(c.runs.size() == 35);
    for (int n = 1; n <= 6; ++n) {
        std::vector<int> hits(c.runs.size(), 0);
        for (int i = 0; i < n; ++i)
            for (std::size_t k : shard_runs(c, Shard{i, n})) ++hits[k];
        for (int h : hits) CHECK(h == 1);
    }
    CHECK(parse_shard("2/4").index == 2);
    CHECK_THROWS_WITH(parse_shard("4/4"), Catch::Contains("--shard"));
    CHECK_THROWS_WITH(parse_shard("x"), Catch::Contains("--shard"));
}

TEST_CASE("campaign: merged shard databases equal a single-machine run") {
    const fs::path d = temp_dir("merge");
    write(d / "m.ini",
          fmt::format("[campaign]\nname = m\nscenario = {}, {}\npolicy = greedy\nrobots = 3..5\n"
                      "replications = 10\n",
                      case_file("case1.ini"), case_file("case2.ini")));
    const std::string b = cli();
    REQUIRE(sh(fmt::format("{} campaign {} --db {} --threads 2 -q", b, (d / "m.ini").string(),
                           (d / "one.db").string())) == 0);
    for (int i = 0; i < 3; ++i)
        REQUIRE(sh(fmt::format("{} campaign {} --db {} --shard {}/3 --threads 1 -q", b,
                               (d / "m.ini").string(), (d / fmt::format("s{}.db", i)).string(),
                               i)) == 0);
    REQUIRE(
        sh(fmt::format("{} merge {} {} {} {}", b, (d / "all.db").string(), (d / "s0.db").string(),
                       (d / "s1.db").string(), (d / "s2.db").string())) == 0);
    // Merging again adds nothing.
    REQUIRE(sh(fmt::format("{} merge {} {}", b, (d / "all.db").string(), (d / "s1.db").string())) ==
            0);
    std::size_t n_one = 0, n_all = 0;
    const Rows one = rows(d / "one.db", &n_one), all = rows(d / "all.db", &n_all);
    CHECK(n_one == 60);
    CHECK(n_all == 60);
    CHECK(one == all);
    const char* per_table =
        "SELECT (SELECT count(*) FROM run) * 1000000 + (SELECT count(*) FROM lower_bound) * 1000 + "
        "(SELECT count(*) FROM run_param) / 13";
    CHECK(test::sql_scalar(d / "one.db", per_table) == test::sql_scalar(d / "all.db", per_table));
    // Bad input: nothing written, exit 2.
    CHECK(sh(fmt::format("{} merge {} {}", b, (d / "x.db").string(),
                         (d / "missing.db").string())) == 2);
    CHECK(!fs::exists(d / "x.db"));
    fs::remove_all(d);
}

TEST_CASE(
    "campaign: SIGKILL mid-way, rerun: no run missing, none twice, results as uninterrupted") {
    const fs::path d = temp_dir("kill");
    write(d / "k.ini",
          fmt::format("[campaign]\nname = k\nscenario = {}\npolicy = greedy\nrobots = 3..6\n"
                      "replications = 2500\n",
                      case_file("case1.ini")));
    const std::string b = cli();
    const std::string db = (d / "k.db").string();
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const int null = ::open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(null, 2);
        execl(b.c_str(), b.c_str(), "campaign", (d / "k.ini").c_str(), "--db", db.c_str(),
              "--threads", "2", "-q", static_cast<char*>(nullptr));
        _exit(127);
    }
    // Kill once some runs are committed (but, with 10000 runs, long before the end).
    long long stored = 0;
    for (int i = 0; i < 400 && stored == 0; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(25));
        try {
            if (fs::exists(db))
                stored = test::sql_scalar(d / "k.db", "SELECT count(*) FROM campaign_run");
        } catch (const std::exception&) {
        }
    }
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    REQUIRE(WIFSIGNALED(status));
    std::size_t n_killed = 0;
    rows(d / "k.db", &n_killed);
    INFO("runs stored before the kill: " << n_killed);
    CHECK(n_killed > 0);
    CHECK(n_killed < 10000);
    // No half-written run: every run has its 13 parameters and 3 bounds.
    CHECK(test::sql_scalar(
              d / "k.db",
              "SELECT count(*) FROM run WHERE run_id NOT IN (SELECT run_id FROM campaign_run)") ==
          0);
    CHECK(test::sql_scalar(d / "k.db", "SELECT count(*) FROM lower_bound") ==
          4 * static_cast<long long>(n_killed));  // ideal, greedy, dqn, instance

    REQUIRE(sh(fmt::format("{} campaign {} --db {} --threads 2 -q", b, (d / "k.ini").string(),
                           db)) == 0);
    REQUIRE(sh(fmt::format("{} campaign {} --db {} --threads 1 -q", b, (d / "k.ini").string(),
                           (d / "ref.db").string())) == 0);
    std::size_t n_resumed = 0, n_ref = 0;
    const Rows resumed = rows(d / "k.db", &n_resumed), ref = rows(d / "ref.db", &n_ref);
    CHECK(n_resumed == 10000);       // none twice
    CHECK(resumed.size() == 10000);  // none missing
    CHECK(test::sql_scalar(d / "k.db", "SELECT count(*) FROM run") == 10000);
    CHECK(resumed == ref);
    fs::remove_all(d);
}

TEST_CASE("campaign: report draws the figures and holds the database's numbers") {
    const fs::path d = temp_dir("report");
    write(
        d / "r.ini",
        fmt::format(
            "[campaign]\nname = r\npolicy = greedy\nreplications = 4\n"
            "[bars]\nscenario = {}\nrobots = 5, 7, 9\n[bounds]\nscenario = {}, {}\nrobots = 2..4\n",
            case_file("case1.ini"), case_file("case1.ini"), case_file("case2.ini")));
    const std::string b = cli();
    REQUIRE(sh(fmt::format("{} campaign {} --db {} -q", b, (d / "r.ini").string(),
                           (d / "r.db").string())) == 0);
    REQUIRE(sh(fmt::format("{} report --db {} --out {}", b, (d / "r.db").string(),
                           (d / "fig").string())) == 0);
    for (const char* f : {"fig9a", "fig11", "fig12", "fig13"})
        for (const char* ext : {".svg", ".png"}) {
            INFO(f << ext);
            REQUIRE(fs::exists(d / "fig" / (std::string(f) + ext)));
            CHECK(fs::file_size(d / "fig" / (std::string(f) + ext)) > 1000);
        }
    CHECK(!fs::exists(d / "fig" / "fig9b.svg"));  // no case 2 at 5 robots
    std::ifstream in(d / "fig" / "report.md");
    std::stringstream md;
    md << in.rdbuf();
    std::ifstream in9(d / "fig" / "fig9a.dat");
    std::stringstream dat9;
    dat9 << in9.rdbuf();
    std::ifstream in12(d / "fig" / "fig12.dat");
    std::stringstream dat12;
    dat12 << in12.rdbuf();
    SQLite::Database db((d / "r.db").string(), SQLite::OPEN_READONLY);
    SQLite::Statement q(db,
                        "SELECT scenario, robots, mean, sd FROM summary WHERE policy = 'greedy'");
    int groups = 0;
    while (q.executeStep()) {
        ++groups;
        // The report's one rounding rule (app/rounding.hpp): a mean of 20 runs is often a tie.
        const std::string mean =
            fmt::format("{:.1f}", seqalloc::tenths(q.getColumn(2).getDouble()));
        const std::string sd = fmt::format("{:.1f}", seqalloc::tenths(q.getColumn(3).getDouble()));
        INFO(q.getColumn(0).getString()
             << " robots " << q.getColumn(1).getInt() << " mean " << mean);
        CHECK(md.str().find("| " + mean + " | " + sd + " |") != std::string::npos);
        if (q.getColumn(0).getString() == "case1" && q.getColumn(1).getInt() == 5)
            CHECK(dat9.str().find(mean + " " + sd) != std::string::npos);
    }
    CHECK(groups == 3 + 3 + 3);
    // The bounds the paper prints, beside ours (case 1, 5 robots: 889.0 / 853.0).
    CHECK(md.str().find("| 889.0 | 853.0 | 889.0 | 853.0 |") != std::string::npos);
    SQLite::Statement b3(
        db,
        "SELECT value FROM lower_bound JOIN run USING (run_id) WHERE scenario = 'case2' AND "
        "robots = 3 AND name = 'greedy' LIMIT 1");
    REQUIRE(b3.executeStep());
    CHECK(dat12.str().find(fmt::format("3 ", 0)) != std::string::npos);
    CHECK(dat12.str().find(fmt::format("{:.1f}", seqalloc::tenths(b3.getColumn(0).getDouble()))) !=
          std::string::npos);
    std::ifstream svg(d / "fig" / "fig11.svg");
    std::stringstream svgs;
    svgs << svg.rdbuf();
    CHECK(svgs.str().find("Fig. 11") != std::string::npos);
    fs::remove_all(d);
}

TEST_CASE("campaign: two processes on one database share the work, nothing twice, no orphan rows") {
    const fs::path d = temp_dir("two");
    write(d / "k.ini",
          fmt::format("[campaign]\nname = two\nscenario = {}\npolicy = greedy\nsegments = 40\n"
                      "robots = 3\nreplications = 12000\nseed = 5\n",
                      case_file("case1.ini")));
    const std::string b = cli();
    const std::string db = (d / "k.db").string();
    // The schema first, so both processes open an existing database.
    REQUIRE(sh(fmt::format("{} run --scenario {} --policy greedy --runs 1 --db {} -q", b,
                           case_file("case1.ini"), db)) == 0);
    std::vector<pid_t> pids;
    for (int i = 0; i < 2; ++i) {
        const pid_t pid = fork();
        REQUIRE(pid >= 0);
        if (pid == 0) {
            const int null = ::open("/dev/null", O_WRONLY);
            dup2(null, 1);
            dup2(null, 2);
            execl(b.c_str(), b.c_str(), "campaign", (d / "k.ini").c_str(), "--db", db.c_str(),
                  "--threads", "1", "-q", static_cast<char*>(nullptr));
            _exit(127);
        }
        pids.push_back(pid);
    }
    for (pid_t pid : pids) {
        int status = 0;
        waitpid(pid, &status, 0);
        CHECK(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == 0);
    }
    std::size_t n = 0;
    const Rows both = rows(d / "k.db", &n);
    CHECK(n == 12000);
    CHECK(both.size() == 12000);
    // Only the one `seqalloc run` row is outside the campaign.
    CHECK(test::sql_scalar(
              d / "k.db",
              "SELECT count(*) FROM run WHERE run_id NOT IN (SELECT run_id FROM campaign_run)") ==
          1);
    CHECK(test::sql_scalar(d / "k.db", "SELECT count(*) FROM lower_bound") ==
          4 * 12001);  // ideal, greedy, dqn, instance
    REQUIRE(sh(fmt::format("{} campaign {} --db {} --threads 2 -q", b, (d / "k.ini").string(),
                           (d / "ref.db").string())) == 0);
    CHECK(both == rows(d / "ref.db"));
    fs::remove_all(d);
}

// Run identities are the keys under which campaign databases resume: the shipped campaign
// files must expand to exactly these runs (hashes of every run key, in expansion order).
// Changed on purpose once: paper.ini's rollout gained base = dqn (DQN + rollout, §IV-B; it had
// been a rollout over greedy with an unused model). Its greedy and DQN runs kept their keys.
TEST_CASE("campaign: the shipped campaign files expand to the runs they always did") {
    const std::pair<const char*, const char*> expected[] = {
        {"paper.ini", "2b0f57580c64fdeca77e5f0e15653db88a58907b13c4a06fad57f65a6664126f"},
        {"loss.ini", "8e2c39833c20acaca89ac2becce637f5b321293dc836258639e4d0abdd6d6f02"},
        {"chain_scaling.ini", "4c1d0bbc181621e080e66947bd709d7e18a13c281c45be0946e09f8e0d114f1e"},
    };
    for (const auto& [file, hash] : expected) {
        const Campaign c = load_campaign(case_file(file));
        std::string all = fmt::format("{} runs, {} dropped\n", c.runs.size(), c.duplicates_dropped);
        for (const auto& r : c.runs) all += fmt::format("{} {} {}\n", r.point, r.run_number, r.key);
        for (const auto& p : c.points)
            all += p.experiment + " " + p.policy + " " + p.policy_config_text + "\n";
        INFO(file);
        CHECK(sha256_hex(all) == hash);
    }
    // Every scenario and communication key away from its default.
    const Campaign c = parse_campaign(
        "[campaign]\npolicy = greedy, rollout?\nrollout.samples = 4, 8\npolicy_opt.verbose = "
        "0\nreplications = 3\n"
        "first_run = 5\nseed = 9\nsegments = 120\nsegment_length = 2.5\ncomm_range = "
        "7.5\nmove_steps = 2\n"
        "robots = 3..4\nhigh_every = 4\nmu_low = 1.5\nmu_high = 20, 30\nmu_leak = 40\np_leak = "
        "0.01\nalpha = 0.1\n"
        "scenario_name = swept\n[chain]\ncomm = chain\nloss_model = gilbert\nloss_rate = "
        "0.1\nburst_length = 3\n"
        "gilbert_bad_loss = 0.9\ngilbert_good_loss = 0.01\nhop_delay = 0.02\ndelay_dist = uniform\n"
        "bitrate = 250000\nstep_seconds = 0.5\nmax_tries = 3\ntimeout = 0.1\nheader_bytes = "
        "6\nstate_bytes = 12\n"
        "action_bytes = 1\n[aloha]\ncomm = aloha\nslot_time = 0.002\nbeacon_frames = "
        "5\nbeacon_slots = 8\n"
        "aloha_max_slots = 5000\n[again]\ncomm = chain\n",
        "/base", "all.ini");
    std::string all = fmt::format("{} runs, {} dropped\n", c.runs.size(), c.duplicates_dropped);
    for (const auto& r : c.runs) all += fmt::format("{} {} {}\n", r.point, r.run_number, r.key);
    for (const auto& p : c.points)
        all += p.experiment + " " + p.policy + " " + p.policy_config_text + "\n";
    CHECK(c.runs.size() == 108);
    CHECK(sha256_hex(all) == "11eeb0e7682866db45aa3248b8758f2b1968eb973f7daac3329961905b5eacc3");
}

namespace {
// A campaign in `d` whose dqn reads a model that does not exist yet, with its train entry
// (a tiny training, as the tests train).
void write_model_campaign(const fs::path& d) {
    fs::create_directories(d / "camp");
    write(d / "camp" / "m.ini",
          fmt::format("[campaign]\nname = models\nscenario = {}\npolicy = greedy, dqn?\n"
                      "dqn.model = ../models/tiny.bin\nreplications = 2\nseed = 1\n"
                      "train = ../models/tiny.bin: --policy dqn --scenario {} --experiences 300 "
                      "--updates 50\n",
                      case_file("case1.ini"), case_file("case1.ini")));
}
std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}
}  // namespace

TEST_CASE("campaign: a missing model is named before the start, with the command that makes it") {
    const std::string b = cli();
    const fs::path d = temp_dir("missing_model");
    write_model_campaign(d);
    // From the campaign's folder and from its parent: the model path is the campaign file's,
    // so both name the same file.
    REQUIRE(sh(fmt::format("(cd {} && {} campaign m.ini --db x.db --dry-run 2> err1.txt)",
                           (d / "camp").string(), b)) == 0);
    REQUIRE(sh(fmt::format("(cd {} && {} campaign camp/m.ini --db x.db --dry-run 2> err2.txt)",
                           d.string(), b)) == 0);
    const std::string err1 = slurp(d / "camp" / "err1.txt"), err2 = slurp(d / "err2.txt");
    INFO(err1 << err2);
    CHECK(err1.find(fmt::format("model ../models/tiny.bin (read by dqn) does not exist: make it "
                                "with `seqalloc train --policy dqn --scenario {} --experiences "
                                "300 --updates 50 --out ../models/tiny.bin --db x.db`",
                                case_file("case1.ini"))) != std::string::npos);
    CHECK(err2.find("model models/tiny.bin (read by dqn) does not exist: make it with "
                    "`seqalloc train") != std::string::npos);
    CHECK(!fs::exists(d / "camp" / "x.db"));
    CHECK(!fs::exists(d / "models"));
    fs::remove_all(d);
}

TEST_CASE("campaign: --train-missing trains the model first and stores it like seqalloc train") {
    const std::string b = cli();
    const fs::path d = temp_dir("train_missing");
    write_model_campaign(d);
    REQUIRE(sh(fmt::format("cd {} && {} campaign camp/m.ini --db x.db --train-missing -q",
                           d.string(), b)) == 0);
    CHECK(fs::is_regular_file(d / "models" / "tiny.bin"));
    CHECK(test::sql_scalar(d / "x.db",
                           "SELECT count(*) FROM model WHERE path LIKE '%/models/tiny.bin'") == 1);
    // Every run ran: greedy and the dqn, 2 each; none skipped.
    CHECK(test::sql_scalar(d / "x.db", "SELECT count(*) FROM campaign_run") == 4);
    CHECK(test::sql_scalar(d / "x.db", "SELECT count(*) FROM run WHERE policy = 'dqn'") == 2);
    fs::remove_all(d);
}

TEST_CASE("campaign: without --db a campaign writes results/NAME/NAME.db, making the folder") {
    const std::string b = cli();
    const fs::path d = temp_dir("default_db");
    write(d / "c.ini", fmt::format("[campaign]\nname = tour\nscenario = {}\npolicy = greedy\n"
                                   "replications = 2\n",
                                   case_file("case1.ini")));
    // A dry run writes nothing, not even the folder.
    REQUIRE(sh(fmt::format("cd {} && {} campaign c.ini --dry-run", d.string(), b)) == 0);
    CHECK(!fs::exists(d / "results"));
    REQUIRE(sh(fmt::format("cd {} && {} campaign c.ini -q", d.string(), b)) == 0);
    CHECK(test::sql_scalar(d / "results" / "tour" / "tour.db",
                           "SELECT count(*) FROM campaign_run") == 2);
    // A --db the user names keeps the rule: its folder must exist.
    CHECK(sh(fmt::format("cd {} && {} campaign c.ini --db nosuch/c.db -q", d.string(), b)) == 2);
    CHECK(!fs::exists(d / "nosuch"));
    fs::remove_all(d);
}
