// tests/test_report.cpp — seqalloc report: names from a database never run as code, and
// variants of one policy are told apart.
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <SQLiteCpp/SQLiteCpp.h>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "cli_helpers.hpp"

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
    CHECK(md.find("| 5 | greedy [] | 3 |") != std::string::npos);
    CHECK(md.find("| 5 | greedy [variant=b] | 3 |") != std::string::npos);
    const std::string dat = slurp(d / "fig" / "fig9a.dat");
    CHECK(dat.find("greedy [variant=b]_mean") != std::string::npos);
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
    CHECK(!fs::exists(d / "gfig" / "scaling_diff.dat"));
}
