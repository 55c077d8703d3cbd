// tests/test_report.cpp — seqalloc report: names from a database never run as code, and
// variants of one policy are told apart; partitioned rollouts and robot failures are paired
// with the runs they are compared with.
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <SQLiteCpp/SQLiteCpp.h>
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "cli_helpers.hpp"
#include "core/config/scenario_io.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "results/result_store.hpp"

namespace fs = std::filesystem;
using seqalloc::test::fresh_temp_dir;
using seqalloc::test::seqalloc_exe;
using seqalloc::test::set_run_column;

namespace {
int sh(const std::string& cmd) {
    return std::system((cmd + " >/dev/null 2>&1").c_str());
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// A database of case-1 greedy runs at 5 robots (the runs of Fig. 9a), 3 runs per policy name.
void make_db(const fs::path& db, const std::vector<std::string>& names) {
    const std::string b = seqalloc_exe();
    REQUIRE(sh(fmt::format(
                "{} run --scenario {}/scenarios/case1.ini --policy greedy --runs {} --db {} -q", b,
                SEQALLOC_SOURCE_DIR, 3 * names.size(), db.string())) == 0);
    SQLite::Database d(db.string(), SQLite::OPEN_READWRITE);
    for (std::size_t i = 0; i < names.size(); ++i) {
        REQUIRE(set_run_column(d, "policy", names[i],
                               fmt::format("run_number BETWEEN {} AND {}", 3 * i, 3 * i + 2)) == 3);
    }
}
// Every figure drawn into `dir` is listed in docs/figures/README.md.
void check_figures_listed(const fs::path& dir) {
    const std::string list = slurp(fs::path(SEQALLOC_SOURCE_DIR) / "docs/figures/README.md");
    int seen = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (e.path().extension() != ".gp") continue;
        // A numbered family (failure_mtbf_1, optimum_gap_r5) is listed once, its number N.
        std::string name = e.path().stem().string();
        std::size_t digits = name.size();
        while (digits > 0 && std::isdigit(static_cast<unsigned char>(name[digits - 1]))) --digits;
        const std::string stem = name.substr(0, digits);
        if (digits < name.size() && (stem.ends_with("_") || stem.ends_with("_r")))
            name = stem + "N";
        INFO(e.path().stem().string());
        CHECK(list.find("| `" + name + "` |") != std::string::npos);
        ++seen;
    }
    CHECK(seen > 0);
}
}  // namespace

TEST_CASE("report: policy names from a database never reach a shell or gnuplot as code") {
    const fs::path d = fresh_temp_dir("report_inject");
    // The two payloads of a gnuplot injection: breaking out of a '...' title into system(),
    // and a newline followed by gnuplot's shell escape '!'. Both would create a file.
    const std::vector<std::string> names = {
        fmt::format("x' . system(\"touch {}\") . '", (d / "pwned1").string()),
        fmt::format("y\n!touch {}\n", (d / "pwned2").string()),
        fmt::format("z`touch {}`", (d / "pwned3").string()),
    };
    make_db(d / "r.db", names);
    const int rc =
        sh(fmt::format("cd {} && {} report --db r.db --out fig", d.string(), seqalloc_exe()));
    CHECK(rc == 0);
    for (const char* f : {"pwned1", "pwned2", "pwned3"}) {
        INFO(f);
        CHECK(!fs::exists(d / f));
        CHECK(!fs::exists(d / "fig" / f));
    }
    REQUIRE(fs::exists(d / "fig" / "fig9a.svg"));
    const std::string gp = slurp(d / "fig" / "fig9a.gp");
    CHECK(gp.find("x'' . system(") != std::string::npos);  // the quote is doubled: still one string
    CHECK(gp.find("\n!") == std::string::npos);
    CHECK(gp.find('`') == std::string::npos);
    // All three names are in the figure, each in one Markdown table row.
    const std::string md = slurp(d / "fig" / "report.md");
    CHECK(md.find("| 5 | y?!touch") != std::string::npos);
    check_figures_listed(d / "fig");
    fs::remove_all(d);
}

TEST_CASE("report: two configurations of one policy are two labelled groups") {
    const fs::path d = fresh_temp_dir("report_variants");
    make_db(d / "r.db", {"greedy", "greedy"});
    {
        SQLite::Database db((d / "r.db").string(), SQLite::OPEN_READWRITE);
        REQUIRE(set_run_column(db, "policy_config", "variant=b", "run_number >= 3") == 3);
    }
    REQUIRE(sh(fmt::format("{} report --db {} --out {}", seqalloc_exe(), (d / "r.db").string(),
                           (d / "fig").string())) == 0);
    const std::string md = slurp(d / "fig" / "report.md");
    CHECK(md.find("| 5 | greedy | 3 |") != std::string::npos);
    CHECK(md.find("| 5 | greedy (variant=b) | 3 |") != std::string::npos);
    const std::string dat = slurp(d / "fig" / "fig9a.dat");
    CHECK(dat.find("greedy (variant=b)_mean") != std::string::npos);
    CHECK(dat.find("# greedy (variant=b) = policy greedy variant=b\n") != std::string::npos);
    fs::remove_all(d);
}

TEST_CASE("report: partitioned rollouts are paired with their base on the same pipelines") {
    const fs::path d = fresh_temp_dir("report_scaling");
    const std::string b = seqalloc_exe();
    auto args = [&](const char* db) {
        return fmt::format(
            "--scenario {}/scenarios/case1.ini --robots 3 --segments 60 --runs 4 --db {} -q",
            SEQALLOC_SOURCE_DIR, (d / db).string());
    };
    const std::string common = args("r.db");
    REQUIRE(sh(fmt::format("{} run --policy greedy {} --seed 2", b, common)) == 0);  // not paired
    REQUIRE(sh(fmt::format("{} run --policy greedy {}", b, common)) == 0);
    for (const char* p0 : {"0", "1"})
        REQUIRE(sh(fmt::format("{} run --policy rollout --policy-opt partition=groups "
                               "--policy-opt p0={} {}",
                               b, p0, common)) == 0);
    REQUIRE(sh(fmt::format("cd {} && {} report --db r.db --out fig", d.string(), b)) == 0);
    const std::string md = slurp(d / "fig" / "report.md");
    REQUIRE(md.find("## Partitioned rollout") != std::string::npos);
    // p0 = 0 is the base's run: every pair differs by exactly nothing.
    CHECK(md.find("| ideal | 0 | greedy | local | 3 | 0 | 4 |") != std::string::npos);
    CHECK(md.find("| 0.0 ± 0.0 | 4 | 0.0 |") != std::string::npos);
    CHECK(md.find("| ideal | 0 | greedy | local | 3 | 1 | 4 |") != std::string::npos);
    for (const char* f : {"scaling_diff.dat", "scaling_wall.dat", "scaling_diff.gp"}) {
        INFO(f);
        CHECK(fs::exists(d / "fig" / f));
    }
    CHECK(slurp(d / "fig" / "scaling_diff.dat").find("\"greedy p0=1\"") != std::string::npos);
    // Without partitioned runs there is no such section.
    REQUIRE(sh(fmt::format("{} run --policy greedy {}", b, args("g.db"))) == 0);
    REQUIRE(sh(fmt::format("cd {} && {} report --db g.db --out gfig", d.string(), b)) == 0);
    CHECK(slurp(d / "gfig" / "report.md").find("Partitioned") == std::string::npos);
    check_figures_listed(d / "fig");
    CHECK(!fs::exists(d / "gfig" / "scaling_diff.dat"));
}

namespace {
// One synthetic run: its completion time and failure figures.
struct FakeRun {
    std::uint64_t number;
    seqalloc::RunStatus status;
    double completion;
    seqalloc::FailureStats failure;
};

// Stores `runs` of greedy on `s` through ResultStore, with `bound` as the failure bound.
void store_runs(seqalloc::ResultStore& store, std::int64_t campaign, const seqalloc::ScenarioDef& s,
                const std::vector<FakeRun>& runs, double bound) {
    seqalloc::RunRecord rec;
    rec.scenario = &s;
    rec.scenario_hash = s.hash();
    rec.policy = "greedy";
    rec.bounds = seqalloc::lower_bounds(s.info());
    rec.bounds.failure = bound;
    for (const FakeRun& r : runs) {
        rec.run_number = r.number;
        rec.result.status = r.status;
        rec.result.completion_steps = r.completion;
        rec.result.failure = r.failure;
        store.add_run(campaign, rec);
    }
}

// Case 1 with failures: mtbf (0 = none) and robots.
seqalloc::ScenarioDef case1_with(double mtbf, int robots = 5, double alpha = -1) {
    seqalloc::ScenarioDef s =
        seqalloc::read_scenario_file(std::string(SEQALLOC_SOURCE_DIR) + "/scenarios/case1.ini");
    s.failure.mtbf = mtbf;
    s.model.robots = robots;
    if (alpha >= 0) s.model.alpha = alpha;
    return s;
}

// A database of failure runs at mtbf 200 and 400 beside their no-failure runs (runs 0..3), a
// no-failure decoy of another scenario stored first, and a 7-robot failure setup without pairs.
void make_failure_db(const fs::path& db) {
    using seqalloc::RunStatus;
    seqalloc::ResultStore store(db.string());
    auto tx = store.begin();
    seqalloc::CampaignInfo info;
    info.name = "failures";
    const std::int64_t c = store.add_campaign(info);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const seqalloc::FailureStats none{};
    store_runs(store, c, case1_with(0, 5, 0.5), {{1, RunStatus::ok, 10, none}}, nan);  // decoy
    store_runs(store, c, case1_with(0),
               {{0, RunStatus::ok, 800, none},
                {1, RunStatus::ok, 810, none},
                {2, RunStatus::ok, 820, none},
                {3, RunStatus::ok, 830, none}},
               nan);
    store_runs(store, c, case1_with(200),
               {{0, RunStatus::failed, 500, {2, 0, 1, 2, 10, 1, 5, 5}},
                {1, RunStatus::ok, 850, {1, 0, 0, 1, 20, 0, 0, 0}},
                {2, RunStatus::ok, 870, {3, 0, 0, 2, 30, 2, 10, 6}},
                {3, RunStatus::ok, 900, {2, 0, 0, 1, 40, 1, 5, 5}}},
               780);
    store_runs(store, c, case1_with(400),
               {{0, RunStatus::ok, 820, {1, 0, 0, 1, 4, 0, 0, 0}},
                {1, RunStatus::ok, 815, {1, 0, 0, 0, 0, 0, 0, 0}}},
               790);
    store_runs(store, c, case1_with(200, 7), {{0, RunStatus::ok, 700, {1, 0, 0, 0, 0, 0, 0, 0}}},
               nan);
    tx.commit();
}
}  // namespace

TEST_CASE("report: robot failures beside the no-failure runs on the same pipelines") {
    const fs::path d = fresh_temp_dir("report_failures");
    make_failure_db(d / "f.db");
    REQUIRE(sh(fmt::format("cd {} && {} report --db f.db --out fig", d.string(), seqalloc_exe())) ==
            0);
    const std::string md = slurp(d / "fig" / "report.md");
    INFO(md);
    REQUIRE(md.find("## Robot failures") != std::string::npos);
    // No run here has an instance bound or an optimum: no such section.
    CHECK(md.find("Distance to the optimum") == std::string::npos);
    // mtbf 200: 4 runs, 1 failed; ok runs 850, 870, 900; pairs 40, 50, 70 (the decoy, another
    // alpha, is no pair); failures 8, lost 1, work 100, splits 4 over 20 steps, longest 6.
    CHECK(md.find("| case1 | 5 | greedy | 200 | 0 | none | lost | 4 | 1 (25.0%) | 873.3 ± 25.2 | "
                  "820.0 | 53.3 ± 15.3 | 3 | 2.00 | 0.25 | 25.0 | 1.00 | 5.0 | 6.0 | 780.0 |") !=
          std::string::npos);
    CHECK(md.find("| case1 | 5 | greedy | 400 | 0 | none | lost | 2 | 0 (0.0%) | 817.5 ± 3.5 | "
                  "805.0 | 12.5 ± 10.6 | 2 | 1.00 | 0.00 | 2.0 | 0.00 | 0.0 | 0.0 | 790.0 |") !=
          std::string::npos);
    // No run of 7 robots without failures: no pair, no bound stored.
    CHECK(md.find("| case1 | 7 | greedy | 200 | 0 | none | lost | 1 | 0 (0.0%) | 700.0 ± 0.0 |  "
                  "|  | 0 | 1.00 | 0.00 | 0.0 | 0.00 | 0.0 | 0.0 |  |") != std::string::npos);
    // The figure: one policy, one series (5 robots) over mtbf 200 and 400.
    const std::string dat = slurp(d / "fig" / "failure_mtbf_1.dat");
    CHECK(dat.find("200 873.33 25.17 820.00\n400 817.50 3.54 805.00\n") != std::string::npos);
    CHECK(!fs::exists(d / "fig" / "failure_mtbf_2.dat"));
    CHECK(fs::exists(d / "fig" / "failure_mtbf_1.gp"));
    // The query file gives the same numbers.
    SQLite::Database db((d / "f.db").string(), SQLite::OPEN_READONLY);
    SQLite::Statement q(db,
                        slurp(fs::path(SEQALLOC_SOURCE_DIR) / "results/queries/failure_table.sql"));
    std::vector<std::string> rows;
    while (q.executeStep()) {
        std::string row;
        for (const char* c : {"robots", "mtbf", "n", "failed", "ok", "mean", "sd", "pairs", "diff",
                              "diff_sd", "failures_run", "lost_run", "work_lost_run", "splits_run",
                              "split_mean", "split_max", "bound"})
            row += q.getColumn(c).getString() + " ";
        rows.push_back(row);
    }
    REQUIRE(rows.size() == 3);
    CHECK(rows[0] == "5 200.0 4 1 3 873.3 25.2 3 53.3 15.3 2.0 0.25 25.0 1.0 5.0 6.0 780.0 ");
    CHECK(rows[1] == "5 400.0 2 0 2 817.5 3.5 2 12.5 10.6 1.0 0.0 2.0 0.0  0.0 790.0 ");
    CHECK(rows[2] == "7 200.0 1 0 1 700.0 0.0 0   1.0 0.0 0.0 0.0  0.0  ");
    // Without failure runs there is no such section.
    REQUIRE(sh(fmt::format("{} run --scenario {}/scenarios/case1.ini --segments 60 --policy "
                           "greedy --runs 2 -q --db {}",
                           seqalloc_exe(), SEQALLOC_SOURCE_DIR, (d / "g.db").string())) == 0);
    REQUIRE(sh(fmt::format("cd {} && {} report --db g.db --out gfig", d.string(),
                           seqalloc_exe())) == 0);
    CHECK(slurp(d / "gfig" / "report.md").find("Robot failures") == std::string::npos);
    CHECK(!fs::exists(d / "gfig" / "failure_mtbf_1.dat"));
    check_figures_listed(d / "fig");
    fs::remove_all(d);
}

namespace {
// One synthetic run of the optimum section: run number, completion, instance bound (NaN:
// none) and, for an optimum run, whether it is proven.
struct GapRun {
    std::uint64_t number;
    double completion, instance;
    int proven = -1;  // -1: not an optimum run
    seqalloc::RunStatus status = seqalloc::RunStatus::ok;
};

void store_gap_runs(seqalloc::ResultStore& store, std::int64_t campaign,
                    const seqalloc::ScenarioDef& s, const std::string& policy,
                    const std::vector<GapRun>& runs) {
    seqalloc::RunRecord rec;
    rec.scenario = &s;
    rec.scenario_hash = s.hash();
    rec.policy = policy;
    rec.bounds = seqalloc::lower_bounds(s.info());
    for (const GapRun& r : runs) {
        rec.run_number = r.number;
        rec.result.status = r.status;
        rec.result.completion_steps = r.completion;
        rec.instance_bound = r.instance;
        rec.extra_bounds.clear();
        rec.extra_scalars.clear();
        if (r.proven >= 0) {  // as `seqalloc optimum` stores them
            rec.extra_bounds = {{"optimum", r.proven ? r.completion : r.completion - 5}};
            rec.extra_scalars = {
                {"proven", r.proven}, {"search_nodes", 1000}, {"search_seconds", 0.5}};
        }
        store.add_run(campaign, rec);
    }
}

seqalloc::ScenarioDef case1_variant(int segments, std::uint64_t seed = 1, double alpha = 0.2) {
    seqalloc::ScenarioDef s =
        seqalloc::read_scenario_file(std::string(SEQALLOC_SOURCE_DIR) + "/scenarios/case1.ini");
    s.model.segments = segments;
    s.seed = seed;
    s.model.alpha = alpha;
    return s;
}

// Case 1 (n_s = 300) runs 0..3 of greedy, dqn and optimum (run 3's optimum unproven, stored
// twice: the shorter one counts), a greedy run 4 that timed out, a greedy decoy of seed 2
// (same scenario hash, other loads) and one of another alpha (another hash, no optimum), and
// n_s = 60 run 0 of greedy and optimum.
void make_optimum_db(const fs::path& db) {
    seqalloc::ResultStore store(db.string());
    auto tx = store.begin();
    seqalloc::CampaignInfo info;
    info.name = "optimum";
    const std::int64_t c = store.add_campaign(info);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const auto a = case1_variant(300), b = case1_variant(60);
    store_gap_runs(store, c, case1_variant(300, 2), "greedy", {{0, 900, 700}});
    store_gap_runs(store, c, case1_variant(300, 1, 0.5), "greedy", {{1, 10, nan}});
    store_gap_runs(store, c, a, "greedy",
                   {{0, 750, 700},
                    {1, 760, 710},
                    {2, 720, 720},
                    {3, 800, 730},
                    {4, 5000, 740, -1, seqalloc::RunStatus::timeout}});
    store_gap_runs(store, c, a, "dqn",
                   {{0, 740, 700}, {1, 730, 710}, {2, 725, 720}, {3, 791, 730}});
    store_gap_runs(
        store, c, a, "optimum",
        {{0, 720, 700, 1}, {1, 730, 710, 1}, {2, 720, 720, 1}, {3, 785, 730, 0}, {3, 780, 730, 0}});
    store_gap_runs(store, c, b, "greedy", {{0, 500, 480}});
    store_gap_runs(store, c, b, "optimum", {{0, 490, 480, 1}});
    tx.commit();
}
}  // namespace

namespace {
// Checks that the table under `heading` of `md` has exactly `rows`, in that order.
void check_table(const std::string& md, const std::string& heading,
                 const std::vector<std::string>& rows) {
    INFO(heading);
    const std::size_t begin = md.find("| scenario", md.find(heading));
    REQUIRE(begin != std::string::npos);
    const std::string table = md.substr(begin, md.find("\n\n", begin) + 1 - begin);
    std::size_t at = 0;
    for (const std::string& row : rows) {
        INFO(row);
        const std::size_t next = table.find(row + "\n");
        REQUIRE(next != std::string::npos);
        CHECK(next >= at);
        at = next;
    }
    // Every line but the header and |---| is one of `rows`.
    CHECK(std::count(table.begin(), table.end(), '\n') == static_cast<long>(rows.size()) + 2);
}

// The rows of results/queries/optimum_table.sql on `db`, as Markdown rows.
std::vector<std::string> optimum_query_rows(const fs::path& db_path) {
    SQLite::Database db(db_path.string(), SQLite::OPEN_READONLY);
    SQLite::Statement q(db,
                        slurp(fs::path(SEQALLOC_SOURCE_DIR) / "results/queries/optimum_table.sql"));
    std::vector<std::string> rows;
    while (q.executeStep()) {
        std::string row = "|";
        for (const char* c :
             {"scenario", "hash", "robots", "n_s", "policy", "n", "proven", "optimum", "mean",
              "gap", "gap_pct", "optimal_pct", "instance", "optimum_minus_instance"})
            row += fmt::format(" {} |", q.getColumn(c).getString());
        rows.push_back(row);
    }
    return rows;
}

// A report row with its numbers as SQLite prints them (no trailing zeros, no %).
std::string as_sqlite(std::string row) {
    for (const auto& [from, to] :
         {std::pair<std::string, std::string>{"%", ""}, {"| 0.00 |", "| 0.0 |"}})
        for (std::size_t p = row.find(from); p != std::string::npos; p = row.find(from, p))
            row.replace(p, from.size(), to);
    return row;
}
}  // namespace

TEST_CASE("report: distance to the instance bound and to the optimum of the same runs") {
    const fs::path d = fresh_temp_dir("report_optimum");
    make_optimum_db(d / "o.db");
    REQUIRE(sh(fmt::format("cd {} && {} report --db o.db --out fig", d.string(), seqalloc_exe())) ==
            0);
    const std::string md = slurp(d / "fig" / "report.md");
    INFO(md);
    REQUIRE(md.find("## Distance to the optimum") != std::string::npos);
    const std::string ha = case1_variant(300).hash().substr(0, 8);
    const std::string hb = case1_variant(60).hash().substr(0, 8);
    // Table A, in report order (n_s 60 first); the decoy of seed 2 counts (its own bound), the
    // one of alpha 0.5 has no bound and the timed-out run is not ok: no row, not counted.
    check_table(
        md, "### Gap to the instance bound",
        {fmt::format(
             "| case1 | {} | 5 | 60 | greedy | 1 | 500.0 | 480.0 | 1.042 | 20.0 | 4.17 | 0.0% |",
             hb),
         fmt::format(
             "| case1 | {} | 5 | 60 | optimum | 1 | 490.0 | 480.0 | 1.021 | 10.0 | 2.08 | 0.0% |",
             hb),
         fmt::format(
             "| case1 | {} | 5 | 300 | greedy | 5 | 786.0 | 712.0 | 1.105 | 74.0 | 10.47 | 20.0% |",
             ha),
         fmt::format(
             "| case1 | {} | 5 | 300 | dqn | 4 | 746.5 | 715.0 | 1.044 | 31.5 | 4.40 | 0.0% |", ha),
         fmt::format(
             "| case1 | {} | 5 | 300 | optimum | 5 | 747.0 | 718.0 | 1.040 | 29.0 | 4.01 | 20.0% |",
             ha)});
    // Table B: the decoys and the timed-out run do not pair; gaps over the three proven
    // pairs; run 3's optimum is the shorter of its two (780).
    const std::vector<std::string> rows_b = {
        fmt::format("| case1 | {} | 5 | 60 | greedy | 1 | 1 | 490.0 | 500.0 | 10.0 | 2.04 | 0.0% | "
                    "480.0 | 10.0 |",
                    hb),
        fmt::format("| case1 | {} | 5 | 60 | optimum | 1 | 1 | 490.0 | 490.0 | 0.0 | 0.00 | "
                    "100.0% | 480.0 | 10.0 |",
                    hb),
        fmt::format("| case1 | {} | 5 | 300 | greedy | 4 | 3 | 737.5 | 757.5 | 20.0 | 2.76 | "
                    "33.3% | 715.0 | 22.5 |",
                    ha),
        fmt::format("| case1 | {} | 5 | 300 | dqn | 4 | 3 | 737.5 | 746.5 | 8.3 | 1.16 | 33.3% | "
                    "715.0 | 22.5 |",
                    ha),
        fmt::format("| case1 | {} | 5 | 300 | optimum | 5 | 3 | 746.0 | 747.0 | 0.0 | 0.00 | "
                    "100.0% | 718.0 | 28.0 |",
                    ha)};
    check_table(md, "### Gap to the optimum", rows_b);
    // The figure: 5 robots, dqn at n_s 300, greedy at 60 and 300, no optimum line.
    const std::string dat = slurp(d / "fig" / "optimum_gap_r5.dat");
    // One series per policy label, pooled over the scenarios of each n_s.
    CHECK(dat.find("# dqn\n# n_s gap_pct gap_steps proven_pairs\n300 1.157 8.33 3\n") !=
          std::string::npos);
    CHECK(dat.find("# greedy\n# n_s gap_pct gap_steps proven_pairs\n60 2.041 10.00 1\n"
                   "300 2.759 20.00 3\n") != std::string::npos);
    CHECK(dat.find("optimum\n") == std::string::npos);
    CHECK(fs::exists(d / "fig" / "optimum_gap_r5.gp"));
    CHECK(md.find("![optimum_gap_r5](optimum_gap_r5.svg)") != std::string::npos);
    // The query file gives table B's rows.
    const std::vector<std::string> rows = optimum_query_rows(d / "o.db");
    REQUIRE(rows.size() == rows_b.size());
    for (std::size_t i = 0; i < rows.size(); ++i) CHECK(rows[i] == as_sqlite(rows_b[i]));
    check_figures_listed(d / "fig");
    fs::remove_all(d);
}

TEST_CASE("report: the paired difference to greedy with its 95 % t-interval, labels for people") {
    const fs::path d = fresh_temp_dir("report_paired");
    const std::string b = seqalloc_exe();
    for (int batch = 0; batch < 3; ++batch)
        REQUIRE(
            sh(fmt::format(
                "{} run --scenario {}/scenarios/case1.ini --policy greedy --runs 4 --db {} -q{}", b,
                SEQALLOC_SOURCE_DIR, (d / "p.db").string(), batch ? " --again" : "")) == 0);
    {
        // Runs 0..3 three times over (run ids 1-4, 5-8, 9-12): greedy 100, 110, 120, 130; the
        // dqn with model A 1, 2, 3, 4 steps slower on the same pipelines, with model B 2 faster.
        SQLite::Database db((d / "p.db").string(), SQLite::OPEN_READWRITE);
        REQUIRE(set_run_column(db, "policy", "dqn", "run_id > 4") == 8);
        REQUIRE(set_run_column(db, "policy_config", "model=../results/paper/dqn_case1.bin",
                               "run_id BETWEEN 5 AND 8") == 4);
        REQUIRE(set_run_column(db, "policy_config", "model=/x/dqn_case1_k2.bin", "run_id > 8") ==
                4);
        db.exec("UPDATE run_data SET completion_time = 90 + 10 * run_id WHERE run_id <= 4");
        db.exec(
            "UPDATE run_data SET completion_time = 46 + 11 * run_id WHERE run_id BETWEEN 5 AND 8");
        db.exec("UPDATE run_data SET completion_time = 8 + 10 * run_id WHERE run_id > 8");
    }
    REQUIRE(sh(fmt::format("cd {} && {} report --db p.db --out fig", d.string(), b)) == 0);
    const std::string md = slurp(d / "fig" / "report.md");
    INFO(md);
    // Differences 1, 2, 3, 4: mean 2.5, sd 1.29, t(0.975, 3) = 3.1824: 2.5 ± 2.054.
    CHECK(md.find("| case1 | 5 | dqn (model dqn_case1) | 4 | 117.5 | 2.5 | 1.3 | [0.4, 4.6] |") !=
          std::string::npos);
    // Differences all -2: sd 0, the interval is the point.
    CHECK(md.find("| case1 | 5 | dqn (model dqn_case1_k2) | 4 | 113.0 | -2.0 | 0.0 | [-2.0, "
                  "-2.0] |") != std::string::npos);
    CHECK(md.find("| case1 | 5 | greedy | 4 | 115.0 | 0.0") == std::string::npos);  // not paired
    const std::string dat = slurp(d / "fig" / "paired_diff.dat");
    CHECK(dat.find("# dqn (model dqn_case1) = policy dqn model=../results/paper/dqn_case1.bin\n") !=
          std::string::npos);
    CHECK(dat.find("\n\"case1, 5 robots\" 2.5 0.4 4.6 -2.0 -2.0 -2.0\n") != std::string::npos);
    CHECK(slurp(d / "fig" / "fig9a.dat").find("dqn (model dqn_case1_k2)_mean") !=
          std::string::npos);
    CHECK(fs::exists(d / "fig" / "paired_diff.svg"));
    check_figures_listed(d / "fig");
    fs::remove_all(d);
}
