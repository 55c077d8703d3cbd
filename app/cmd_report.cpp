// seqalloc report — the figures of the paper (Figs. 9–13) from a results database, with gnuplot.
//
// For every figure DIR gets NAME.dat (the numbers), NAME.gp (the gnuplot script), NAME.svg and
// NAME.png, and DIR/report.md a table of every figure's numbers with the paper's printed values
// beside ours where the paper gives them. Figures whose runs are not in the database are listed
// as missing in report.md. Bars: mean ± sd of the completion time per policy; lines: the lower
// bounds of eqs. (2), (3), (13) against the robot count.
#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <fmt/ranges.h>
#include <set>

#include "app/cli.hpp"
#include "core/scenario_io.hpp"
#include "results/merge.hpp"

namespace seqalloc::cli {

namespace {
namespace fs = std::filesystem;

struct Group {
    std::string scenario, policy;
    int robots = 0;
    long long n = 0;
    double mean = 0, sd = 0, ideal = 0, greedy = 0, dqn = 0;
    int high_tasks = 0;
};

struct PaperValue {
    const char* scenario;
    int robots;
    double greedy, dqn;
};
// §V: the lower bounds the paper prints (Figs. 9a, 10a, 11).
constexpr PaperValue kPaper[] = {
    {"case1", 5, 889.0, 853.0}, {"case3", 5, 978.3, 888.3}, {"case1", 7, 729.3, 695.0}, {"case1", 9, 637.2, 607.2}};

std::optional<PaperValue> paper_value(const std::string& s, int robots) {
    for (const auto& p : kPaper)
        if (s == p.scenario && robots == p.robots) return p;
    return std::nullopt;
}

int policy_rank(const std::string& p) {
    if (p == "greedy") return 0;
    if (p == "dqn") return 1;
    if (p == "rollout") return 2;
    return 3;
}

std::vector<Group> load_groups(SQLite::Database& db, const std::string& campaign) {
    const bool filter = !campaign.empty();
    const std::string sql = std::string(
        "SELECT r.scenario, r.policy, r.robots, COUNT(*), AVG(r.completion_time), "
        "CASE WHEN COUNT(*) > 1 THEN sqrt(MAX(0, (SUM(r.completion_time*r.completion_time) - "
        "SUM(r.completion_time)*SUM(r.completion_time)/COUNT(*)) / (COUNT(*)-1))) ELSE 0 END, "
        "AVG((SELECT value FROM lower_bound b WHERE b.run_id = r.run_id AND b.name = 'ideal')), "
        "AVG((SELECT value FROM lower_bound b WHERE b.run_id = r.run_id AND b.name = 'greedy')), "
        "AVG((SELECT value FROM lower_bound b WHERE b.run_id = r.run_id AND b.name = 'dqn')), "
        "MAX((SELECT CAST(s.value AS INTEGER) / MAX(1, CAST(h.value AS INTEGER)) FROM run_param s, run_param h "
        "     WHERE s.run_id = r.run_id AND s.name = 'segments' AND h.run_id = r.run_id AND h.name = 'high_every')) "
        "FROM run r ") +
        (filter ? "JOIN campaign_run l ON l.run_id = r.run_id AND l.campaign_name = ? " : "") +
        "WHERE r.status = 'ok' GROUP BY r.scenario, r.scenario_hash, r.policy, r.robots ORDER BY r.scenario, r.robots";
    SQLite::Statement q(db, sql);
    if (filter) q.bind(1, campaign);
    std::vector<Group> out;
    while (q.executeStep()) {
        Group g;
        g.scenario = q.getColumn(0).getString();
        g.policy = q.getColumn(1).getString();
        g.robots = q.getColumn(2).getInt();
        g.n = q.getColumn(3).getInt64();
        g.mean = q.getColumn(4).getDouble();
        g.sd = q.getColumn(5).getDouble();
        g.ideal = q.getColumn(6).getDouble();
        g.greedy = q.getColumn(7).getDouble();
        g.dqn = q.getColumn(8).getDouble();
        g.high_tasks = q.getColumn(9).getInt();
        out.push_back(g);
    }
    std::stable_sort(out.begin(), out.end(), [](const Group& a, const Group& b) {
        if (a.scenario != b.scenario) return a.scenario < b.scenario;
        if (a.robots != b.robots) return a.robots < b.robots;
        return policy_rank(a.policy) < policy_rank(b.policy) ||
               (policy_rank(a.policy) == policy_rank(b.policy) && a.policy < b.policy);
    });
    return out;
}

std::string num(double v) { return fmt::format("{:.1f}", v); }

struct Figure {
    std::string name, title, caption;
};

bool have_gnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

bool run_gnuplot(const fs::path& script) {
    const std::string log = script.string() + ".log";
    const std::string cmd = fmt::format("gnuplot '{}' 2>'{}'", script.string(), log);
    const bool ok = std::system(cmd.c_str()) == 0;
    std::error_code ec;
    if (ok && fs::exists(log, ec) && fs::file_size(log, ec) == 0) fs::remove(log, ec);
    return ok;
}

std::string gp_header() {
    // Written twice: SVG, then PNG (the same plot, replotted).
    return "set encoding utf8\nset key outside right top\nset grid ytics\n";
}

void write_gp(const fs::path& gp, const fs::path& base, const std::string& body) {
    std::ofstream s(gp);
    s << "# seqalloc report: gnuplot " << gp.filename().string() << "\n" << gp_header();
    s << "set terminal svg size 800,500 dynamic enhanced font 'Sans,12'\n";
    s << "set output '" << base.filename().string() << ".svg'\n";
    s << body;
    s << "set terminal pngcairo size 800,500 enhanced font 'Sans,10'\n";
    s << "set output '" << base.filename().string() << ".png'\n";
    s << "replot\nunset output\n";
}

// Runs DIR/NAME.gp in DIR; records NAME's SVG and PNG as written, or NAME as failed.
void plot(const fs::path& out, const std::string& name, std::vector<std::string>& written,
          std::vector<std::string>& failed) {
    const fs::path cwd = fs::current_path();
    fs::current_path(out);
    const bool ok = run_gnuplot(name + ".gp");
    fs::current_path(cwd);
    if (ok) {
        written.push_back((out / name).string() + ".svg");
        written.push_back((out / name).string() + ".png");
    } else {
        failed.push_back(name);
    }
}
}  // namespace

int cmd_report(const std::vector<std::string>& args) {
    po::options_description desc("report options");
    desc.add_options()
        ("db", po::value<std::string>()->default_value("results/seqalloc.db"), "SQLite results database")
        ("out", po::value<std::string>()->default_value("docs/figures"), "folder for the figures and report.md")
        ("campaign", po::value<std::string>(), "only the runs of this campaign (default: every run in the database)")
        ("json", "print the files written as JSON");
    po::variables_map vm;
    if (parse_or_help(args, desc, vm, "seqalloc report [--db F] [--out DIR] [--campaign NAME]",
                      "Draws Figs. 9-13 of the paper from the database with gnuplot (SVG and PNG) and writes\n"
                      "DIR/report.md: every figure's numbers, the paper's printed bounds beside ours.\n"
                      "Fig. 9a/9b/10a/10b: cases 1-4 at 5 robots; Fig. 11: case 1 at 7 and 9 robots;\n"
                      "Fig. 12: the three lower bounds against the robot count for n_sh = 60 (case 1) and 30 (case 2);\n"
                      "Fig. 13: T_greedy - T_dqn bound against the robot count."))
        return kExitOk;
    const std::string db_path = vm["db"].as<std::string>();
    const fs::path out = vm["out"].as<std::string>();
    const std::string campaign = vm.count("campaign") ? vm["campaign"].as<std::string>() : "";
    if (!fs::exists(db_path)) throw InputError(fmt::format("--db {}: no such file", db_path));
    try {
        check_result_db(db_path);
    } catch (const std::runtime_error& e) {
        throw InputError(fmt::format("--db {}", e.what()));
    }
    SQLite::Database db(db_path, SQLite::OPEN_READONLY);
    if (!campaign.empty()) {
        const bool links =
            db.execAndGet("SELECT count(*) FROM sqlite_master WHERE type='table' AND name='campaign_run'").getInt() > 0;
        int n = 0;
        if (links) {
            SQLite::Statement q(db, "SELECT count(*) FROM campaign_run WHERE campaign_name = ?");
            q.bind(1, campaign);
            if (q.executeStep()) n = q.getColumn(0).getInt();
        }
        if (n == 0) throw InputError(fmt::format("--campaign {}: no runs of that campaign in {}", campaign, db_path));
    }
    const auto groups = load_groups(db, campaign);
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) throw InputError(fmt::format("--out {}: cannot create: {}", out.string(), ec.message()));

    const bool gnuplot = have_gnuplot();
    std::vector<std::string> written, missing, failed;
    std::ostringstream md;
    md << "# seqalloc report\n\nFrom `" << db_path << "`" << (campaign.empty() ? "" : " (campaign `" + campaign + "`)")
       << ", drawn by `seqalloc report`. Completion times in time steps, mean ± sd over n runs; bounds from eqs. (2), "
          "(3), (13). *Paper* columns: the values printed in §V of Guo & Ofori (blank where the paper gives none).\n\n";

    // ---- Bar figures (Figs. 9-11) ----
    struct BarFig {
        const char* name;
        const char* title;
        const char* scenario;
        std::vector<int> robots;
    };
    const BarFig bars[] = {
        {"fig9a", "Fig. 9a: case 1 (l_{sens} = 5), 5 robots", "case1", {5}},
        {"fig9b", "Fig. 9b: case 2 (l_{sens} = 10), 5 robots", "case2", {5}},
        {"fig10a", "Fig. 10a: case 3 ({/Symbol m}_l = 5), 5 robots", "case3", {5}},
        {"fig10b", "Fig. 10b: case 4 ({/Symbol a} = 0.02), 5 robots", "case4", {5}},
        {"fig11", "Fig. 11: case 1 with 7 and 9 robots", "case1", {7, 9}},
    };
    for (const auto& f : bars) {
        std::vector<const Group*> sel;
        std::vector<std::string> policies;
        for (const auto& g : groups)
            if (g.scenario == f.scenario && std::find(f.robots.begin(), f.robots.end(), g.robots) != f.robots.end()) {
                sel.push_back(&g);
                if (std::find(policies.begin(), policies.end(), g.policy) == policies.end()) policies.push_back(g.policy);
            }
        std::stable_sort(policies.begin(), policies.end(),
                         [](const std::string& a, const std::string& b) { return policy_rank(a) < policy_rank(b); });
        std::string plain_title = f.title;
        md << "## " << f.name << ": " << f.scenario << ", " << fmt::format("{}", fmt::join(f.robots, " and "))
           << " robots\n\n";
        if (sel.empty()) {
            md << "*No runs in the database for this figure.*\n\n";
            missing.push_back(f.name);
            continue;
        }
        md << "| robots | policy | n | mean | sd | ideal bound | greedy bound | dqn bound | paper greedy bound | paper dqn "
              "bound |\n|---|---|---|---|---|---|---|---|---|---|\n";
        for (const Group* g : sel) {
            const auto p = paper_value(g->scenario, g->robots);
            md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", g->robots, g->policy, g->n,
                              num(g->mean), num(g->sd), num(g->ideal), num(g->greedy), num(g->dqn),
                              p ? num(p->greedy) : "", p ? num(p->dqn) : "");
        }
        const std::set<std::string> present(policies.begin(), policies.end());
        std::string absent;
        for (const char* want : {"greedy", "dqn", "rollout"})
            if (!present.count(want)) absent += (absent.empty() ? "" : ", ") + std::string(want);
        if (!absent.empty()) md << "\nNot in the database (the paper shows them): " << absent << ".\n";
        md << "\n![" << f.name << "](" << f.name << ".svg)\n\n";

        // Data: one row per robot count; per policy mean and sd columns.
        const fs::path base = out / f.name;
        {
            std::ofstream d(base.string() + ".dat");
            d << "# " << plain_title << "\n# robots";
            for (const auto& p : policies) d << " " << p << "_mean " << p << "_sd";
            d << "\n";
            for (int r : f.robots) {
                bool any = false;
                std::string line = fmt::format("\"{} robots\"", r);
                for (const auto& p : policies) {
                    const Group* hit = nullptr;
                    for (const Group* g : sel)
                        if (g->robots == r && g->policy == p) hit = g;
                    if (hit) any = true;
                    line += hit ? fmt::format(" {} {}", num(hit->mean), num(hit->sd)) : " NaN NaN";
                }
                if (any) d << line << "\n";
            }
        }
        std::string body = fmt::format(
            "set title \"{}\"\nset ylabel 'task completion time (time steps)'\nset style data histograms\n"
            "set style histogram errorbars gap 2 lw 1\nset style fill solid 0.6 border -1\nset boxwidth 0.9\n"
            "set yrange [0:*]\nset offsets 0, 0, graph 0.05, 0\n",
            f.title);
        body += "plot ";
        for (std::size_t i = 0; i < policies.size(); ++i)
            body += fmt::format("{}'{}.dat' using {}:{}{} title '{}'", i ? ", " : "", f.name, 2 + 2 * i, 3 + 2 * i,
                                i == 0 ? ":xtic(1)" : "", policies[i]);
        body += "\n";
        write_gp(base.string() + ".gp", base, body);
        written.push_back(base.string() + ".dat");
        if (gnuplot) plot(out, f.name, written, failed);
    }

    // ---- Bounds against the robot count (Figs. 12, 13) ----
    // One series per scenario with n_sh = 60 and 30: case1 and case2 by name, else any scenario with that n_sh.
    struct Series {
        std::string scenario;
        int high_tasks;
        std::map<int, const Group*> by_robots;
    };
    std::vector<Series> series;
    for (int nsh : {60, 30}) {
        const std::string preferred = nsh == 60 ? "case1" : "case2";
        Series s{preferred, nsh, {}};
        for (const auto& g : groups)
            if (g.scenario == preferred && g.high_tasks == nsh && !s.by_robots.count(g.robots)) s.by_robots[g.robots] = &g;
        if (s.by_robots.size() >= 2) series.push_back(s);
    }
    md << "## fig12: lower bounds against the robot count (n_sh = 60 and 30)\n\n";
    md << "## fig13: T_greedy - T_dqn lower bound against the robot count\n\n";
    if (series.empty()) {
        md << "*No sweep over robots for case 1 / case 2 in the database.*\n\n";
        missing.push_back("fig12");
        missing.push_back("fig13");
    } else {
        md << "| n_sh | scenario | robots | ideal (2) | greedy (3) | dqn (13) | greedy - dqn | greedy sim. mean | paper "
              "greedy | paper dqn |\n|---|---|---|---|---|---|---|---|---|---|\n";
        {
            std::ofstream d((out / "fig12.dat").string());
            d << "# Fig. 12/13: lower bounds against robots; one block per n_sh (index 0: first series)\n";
            for (std::size_t si = 0; si < series.size(); ++si) {
                const auto& s = series[si];
                d << "# n_sh = " << s.high_tasks << " (" << s.scenario << ")\n# robots ideal greedy dqn greedy_minus_dqn\n";
                for (const auto& [r, g] : s.by_robots) {
                    d << fmt::format("{} {} {} {} {}\n", r, num(g->ideal), num(g->greedy), num(g->dqn),
                                     num(g->greedy - g->dqn));
                    const Group* sim = nullptr;
                    for (const auto& h : groups)
                        if (h.scenario == s.scenario && h.robots == r && h.policy == "greedy") sim = &h;
                    const auto p = paper_value(s.scenario, r);
                    md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", s.high_tasks, s.scenario, r,
                                      num(g->ideal), num(g->greedy), num(g->dqn), num(g->greedy - g->dqn),
                                      sim ? num(sim->mean) : "", p ? num(p->greedy) : "", p ? num(p->dqn) : "");
                }
                d << "\n\n";
            }
        }
        md << "\n![fig12](fig12.svg)\n\n![fig13](fig13.svg)\n\n";
        std::string b12 =
            "set title 'Fig. 12: lower bounds on the task completion time'\nset xlabel 'number of robots n_r'\n"
            "set ylabel 'time steps'\nset style data linespoints\nplot ";
        std::string b13 = "set title 'Fig. 13: T^{greedy}_{lower} - T^{dqn}_{lower}'\nset xlabel 'number of robots n_r'\n"
                          "set ylabel 'time steps'\nset style data linespoints\nset xzeroaxis\nplot ";
        for (std::size_t si = 0; si < series.size(); ++si) {
            const int n = series[si].high_tasks;
            b12 += fmt::format("{}'fig12.dat' index {} using 1:3 title 'greedy (3), n_{{sh}} = {}' lw 2, "
                               "'' index {} using 1:4 title 'DQN (13), n_{{sh}} = {}' lw 2, "
                               "'' index {} using 1:2 title 'ideal (2), n_{{sh}} = {}' lw 2 dt 2",
                               si ? ", " : "", si, n, si, n, si, n);
            b13 += fmt::format("{}'fig12.dat' index {} using 1:5 title 'n_{{sh}} = {}' lw 2", si ? ", " : "", si, n);
        }
        write_gp(out / "fig12.gp", out / "fig12", b12 + "\n");
        write_gp(out / "fig13.gp", out / "fig13", b13 + "\n");
        written.push_back((out / "fig12.dat").string());
        if (gnuplot)
            for (const char* n : {"fig12", "fig13"}) plot(out, n, written, failed);
    }

    // ---- Everything in the database ----
    md << "## All groups\n\n| scenario | robots | policy | n | mean | sd | ideal | greedy bound | dqn bound |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : groups)
        md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", g.scenario, g.robots, g.policy, g.n,
                          num(g.mean), num(g.sd), num(g.ideal), num(g.greedy), num(g.dqn));
    {
        std::ofstream f(out / "report.md");
        f << md.str();
    }
    written.push_back((out / "report.md").string());
    if (vm.count("json")) {
        std::cout << nlohmann::json{{"written", written}, {"missing", missing}, {"failed", failed}, {"gnuplot", gnuplot}}
                         .dump()
                  << "\n";
    } else {
        std::cout << fmt::format("report: {} files in {} ({} figures missing data{})\n", written.size(), out.string(),
                                 missing.size(), missing.empty() ? "" : ": " + fmt::format("{}", fmt::join(missing, ", ")));
    }
    if (!gnuplot) {
        std::cerr << "seqalloc report: gnuplot not found (Debian: apt-get install gnuplot-nox); wrote data, scripts and "
                     "report.md only\n";
        return kExitFailure;
    }
    if (!failed.empty()) {
        std::cerr << fmt::format("seqalloc report: gnuplot failed for {} (see DIR/NAME.gp.log)\n", fmt::join(failed, ", "));
        return kExitFailure;
    }
    return kExitOk;
}

}  // namespace seqalloc::cli
