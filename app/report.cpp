#include "app/report.hpp"
#include "results/db_files.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "app/gnuplot.hpp"
#include "app/moments.hpp"
#include "app/report_text.hpp"
#include "app/rounding.hpp"
#include "app/run_rows.hpp"
#include "core/config/scenario.hpp"
#include "results/campaign_store.hpp"
#include "results/merge.hpp"
#include "results/schema_sql.hpp"

namespace seqalloc::cli {

namespace {
namespace fs = std::filesystem;

// ---- The figures (§V of Guo & Ofori) ----

// Figs. 9–11: bars of mean ± sd completion time per policy.
struct BarFigure {
    const char* name;
    const char* title;  // gnuplot enhanced text
    const char* scenario;
    std::vector<int> robots;
};
const BarFigure kBarFigures[] = {
    {"fig9a", "Fig. 9a: case 1 (l_{sens} = 5), 5 robots", "case1", {5}},
    {"fig9b", "Fig. 9b: case 2 (l_{sens} = 10), 5 robots", "case2", {5}},
    {"fig10a", "Fig. 10a: case 3 ({/Symbol m}_l = 5), 5 robots", "case3", {5}},
    {"fig10b", "Fig. 10b: case 4 ({/Symbol a} = 0.02), 5 robots", "case4", {5}},
    {"fig11", "Fig. 11: case 1 with 7 and 9 robots", "case1", {7, 9}},
};

// Figs. 12 and 13: the bounds against the robot count, one series per n_sh (Table II cases).
struct BoundSeriesSpec {
    int high_tasks;  // n_sh
    const char* scenario;
};
constexpr BoundSeriesSpec kBoundSeries[] = {{60, "case1"}, {30, "case2"}};

// The lower bounds the paper prints (Figs. 9a, 10a, 11), shown beside ours.
struct PaperValue {
    const char* scenario;
    int robots;
    double greedy, dqn;
};
constexpr PaperValue kPaper[] = {{"case1", 5, 889.0, 853.0},
                                 {"case3", 5, 978.3, 888.3},
                                 {"case1", 7, 729.3, 695.0},
                                 {"case1", 9, 637.2, 607.2}};

const PaperValue* paper_value(const std::string& scenario, int robots) {
    for (const auto& p : kPaper)
        if (scenario == p.scenario && robots == p.robots) return &p;
    return nullptr;
}

std::string num(double v) {
    return fmt::format("{:.1f}", tenths(v));
}

// ---- Loading ----

// Copies the runs in scope into an in-memory database with this build's schema, so the
// report reads the schema's views whatever the file holds and whichever runs are chosen.
void copy_scope(SQLite::Database& mem, const std::string& db_path, const std::string& campaign) {
    // The tables the summary views read, as version 2 has them (version 3 stores them
    // normalised behind views of these names), then the views. Every schema version has the
    // run columns (app/run_rows.hpp), in any order: they are copied by name.
    mem.exec(run_table_sql("run"));
    mem.exec(
        "CREATE TABLE run_param (run_id INTEGER NOT NULL, name TEXT NOT NULL, value NOT NULL, "
        "PRIMARY KEY (run_id, name)) WITHOUT ROWID;"
        "CREATE TABLE lower_bound (run_id INTEGER NOT NULL, name TEXT NOT NULL, value REAL NOT "
        "NULL, PRIMARY KEY (run_id, name)) WITHOUT ROWID;");
    mem.exec(kViewsSql);
    SQLite::Statement att(mem, "ATTACH DATABASE ? AS src");
    att.bind(1, read_only_uri(db_path));  // read only, in a folder one cannot write too
    att.exec();
    if (!campaign.empty()) {
        if (has_campaign_links(mem, "src")) {
            SQLite::Statement ins(
                mem, fmt::format("INSERT INTO main.run ({0}) SELECT {0} FROM src.run WHERE run_id "
                                 "IN (SELECT run_id FROM src.campaign_run WHERE campaign_name = ?)",
                                 run_column_list()));
            ins.bind(1, campaign);
            ins.exec();
        }
        if (mem.execAndGet("SELECT count(*) FROM main.run").getInt64() == 0)
            throw InputError(
                fmt::format("--campaign {}: no runs of that campaign in {}", campaign, db_path));
    } else {
        mem.exec(
            fmt::format("INSERT INTO main.run ({0}) SELECT {0} FROM src.run", run_column_list()));
    }
    mem.exec(
        "INSERT INTO main.lower_bound SELECT * FROM src.lower_bound WHERE run_id IN (SELECT run_id "
        "FROM main.run)");
    mem.exec(
        "INSERT INTO main.run_param (run_id, name, value) SELECT run_id, name, value FROM "
        "src.run_param WHERE name IN ('segments', 'high_every') "
        "AND run_id IN (SELECT run_id FROM main.run)");
    mem.exec("DETACH DATABASE src");
}

constexpr const char* kGroupsSql = R"sql(
SELECT s.scenario, s.scenario_hash, s.policy, s.policy_config, s.robots, s.n, s.mean, s.sd,
       bi.value AS ideal, bg.value AS greedy, bd.value AS dqn,
       (SELECT MAX(CAST(p.value AS INTEGER) / MAX(1, CAST(q.value AS INTEGER)))
          FROM run r JOIN run_param p ON p.run_id = r.run_id AND p.name = 'segments'
                     JOIN run_param q ON q.run_id = r.run_id AND q.name = 'high_every'
         WHERE r.scenario_hash = s.scenario_hash) AS high_tasks
FROM summary s
LEFT JOIN summary_bounds bi ON bi.bound = 'ideal' AND bi.scenario_hash = s.scenario_hash
     AND bi.scenario = s.scenario
     AND bi.policy = s.policy AND bi.policy_config = s.policy_config AND bi.robots = s.robots
LEFT JOIN summary_bounds bg ON bg.bound = 'greedy' AND bg.scenario_hash = s.scenario_hash
     AND bg.scenario = s.scenario
     AND bg.policy = s.policy AND bg.policy_config = s.policy_config AND bg.robots = s.robots
LEFT JOIN summary_bounds bd ON bd.bound = 'dqn' AND bd.scenario_hash = s.scenario_hash
     AND bd.scenario = s.scenario
     AND bd.policy = s.policy AND bd.policy_config = s.policy_config AND bd.robots = s.robots
)sql";
// Where each column of kGroupsSql goes, by its name.
constexpr std::pair<const char*, std::string ReportGroup::*> kTextColumns[] = {
    {"scenario", &ReportGroup::scenario},
    {"scenario_hash", &ReportGroup::scenario_hash},
    {"policy", &ReportGroup::policy},
    {"policy_config", &ReportGroup::policy_config}};
constexpr std::pair<const char*, double ReportGroup::*> kRealColumns[] = {
    {"mean", &ReportGroup::mean},
    {"sd", &ReportGroup::sd},
    {"ideal", &ReportGroup::ideal},
    {"greedy", &ReportGroup::greedy},
    {"dqn", &ReportGroup::dqn}};

// Labels: the policy name, plus its options or its scenario's hash where two groups of one
// scenario name and robot count would otherwise read alike.
// " (base NAME)" for a policy run over a base policy (base=NAME in its options), else "".
std::string base_of(const std::string& config) {
    const std::string base = policy_option(config, "base");
    return base.empty() ? "" : " (base " + report_cell(base) + ")";
}

// The greedy run of the same pipeline beside every other ok run; a run stored twice (by two
// campaigns: the same result) counts once.
std::string pairs_sql(const RunRowReader& rows) {
    return fmt::format(R"sql(
SELECT {}
FROM run p
JOIN (SELECT scenario_hash, robots, seed, run_number, MIN(completion_time) AS completion_time
        FROM run WHERE status = 'ok' AND policy = 'greedy' AND policy_config = ''
       GROUP BY scenario_hash, robots, seed, run_number) g
  ON g.scenario_hash = p.scenario_hash AND g.robots = p.robots AND g.seed = p.seed
     AND g.run_number = p.run_number
WHERE p.status = 'ok' AND NOT (p.policy = 'greedy' AND p.policy_config = '')
GROUP BY {}, p.seed, p.run_number
ORDER BY p.seed, p.run_number
)sql",
                       rows.select("p"), rows.columns("p"));
}

void add_pairs(SQLite::Database& mem, std::vector<ReportGroup>& groups) {
    using Key = std::tuple<std::string, std::string, std::string, std::string, int>;
    std::map<Key, std::vector<double>> diffs;
    const RunRowReader rows({&RunRow::scenario, &RunRow::scenario_hash, &RunRow::policy,
                             &RunRow::policy_config, &RunRow::robots},
                            {{"diff", "MIN(p.completion_time) - g.completion_time"}});
    SQLite::Statement q(mem, pairs_sql(rows));
    while (q.executeStep()) {
        const RunRow p = rows.read(q);
        diffs[Key{p.scenario, p.scenario_hash, p.policy, p.policy_config, p.robots}].push_back(
            rows.extra(q, "diff").getDouble());
    }
    for (ReportGroup& g : groups) {
        const auto it =
            diffs.find(Key{g.scenario, g.scenario_hash, g.policy, g.policy_config, g.robots});
        if (it == diffs.end()) continue;
        const TInterval t = t_interval(it->second);
        g.pairs = static_cast<long long>(it->second.size());
        g.diff_mean = t.mean;
        g.diff_sd = t.sd;
        g.diff_lo = t.lo;
        g.diff_hi = t.hi;
    }
}

void label_groups(std::vector<ReportGroup>& groups) {
    std::map<std::tuple<std::string, int, std::string>,
             std::set<std::pair<std::string, std::string>>>
        variants;
    for (const auto& g : groups)
        variants[{g.scenario, g.robots, g.policy}].insert({g.policy_config, g.scenario_hash});
    for (auto& g : groups) {
        const auto& v = variants[{g.scenario, g.robots, g.policy}];
        std::set<std::string> configs;
        for (const auto& [config, hash] : v) configs.insert(config);
        g.label = report_cell(g.policy) + base_of(g.policy_config);
        if (v.size() > 1) g.label = report_cell(config_label(g.policy, g.policy_config));
        if (v.size() > 1 && configs.size() != v.size())
            g.label += " [scenario " + g.scenario_hash.substr(0, 8) + "]";
    }
}
}  // namespace

TInterval t_interval(const std::vector<double>& x) {
    Moments m;
    for (double v : x) m.add(v);
    TInterval t{m.mean(), m.sd(), m.mean(), m.mean()};
    if (m.n < 2) return t;
    const boost::math::students_t dist(static_cast<double>(m.n - 1));
    const double half = boost::math::quantile(boost::math::complement(dist, 0.025)) * t.sd /
                        std::sqrt(static_cast<double>(m.n));
    t.lo = t.mean - half;
    t.hi = t.mean + half;
    return t;
}

std::vector<ReportGroup> load_report_groups(const std::string& db_path,
                                            const std::string& campaign) {
    check_result_input(db_path);
    SQLite::Database mem(":memory:",
                         SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE | SQLite::OPEN_URI);
    copy_scope(mem, db_path, campaign);
    SQLite::Statement q(mem, kGroupsSql);
    std::vector<ReportGroup> out;
    while (q.executeStep()) {
        ReportGroup g;
        for (const auto& [column, member] : kTextColumns)
            g.*member = q.getColumn(column).getString();
        for (const auto& [column, member] : kRealColumns)
            g.*member = q.getColumn(column).getDouble();
        g.robots = q.getColumn("robots").getInt();
        g.n = q.getColumn("n").getInt64();
        g.high_tasks = q.getColumn("high_tasks").getInt();
        out.push_back(std::move(g));
    }
    std::sort(out.begin(), out.end(), [](const ReportGroup& a, const ReportGroup& b) {
        return std::tuple(a.scenario, a.robots, policy_rank(a.policy), a.policy, a.policy_config,
                          a.scenario_hash) < std::tuple(b.scenario, b.robots, policy_rank(b.policy),
                                                        b.policy, b.policy_config, b.scenario_hash);
    });
    label_groups(out);
    add_pairs(mem, out);
    return out;
}

namespace {

// ---- Writing ----

class Writer {
public:
    Writer(fs::path out, std::optional<fs::path> gnuplot)
        : out_(std::move(out)), gnuplot_(std::move(gnuplot)) {}

    void text(const std::string& name, const std::string& content) {
        std::ofstream f(out_ / name);
        f << content;
        if (!f) throw std::runtime_error(fmt::format("cannot write {}", (out_ / name).string()));
        files.written.push_back((out_ / name).string());
    }
    // NAME.gp around `body` (SVG, then the same plot replotted as PNG), then gnuplot on it.
    void plot(const std::string& name, const std::string& body) {
        text(name + ".gp",
             fmt::format(
                 "# seqalloc report: gnuplot {0}.gp\nset encoding utf8\nset key outside right top\n"
                 "set grid ytics\nset terminal svg size 800,500 dynamic enhanced font 'Sans,12'\n"
                 "set output '{0}.svg'\n{1}set terminal pngcairo size 800,500 enhanced font "
                 "'Sans,10'\nset output '{0}.png'\nreplot\nunset output\n",
                 name, body));
        if (!gnuplot_) return;
        if (!run_gnuplot(*gnuplot_, out_, name + ".gp")) {
            files.failed.push_back(name);
            return;
        }
        for (const char* ext : {".svg", ".png"})
            files.written.push_back((out_ / (name + ext)).string());
    }

    ReportFiles files;

private:
    fs::path out_;
    std::optional<fs::path> gnuplot_;
};

std::string bar_table(const std::vector<const ReportGroup*>& sel) {
    std::string md =
        "| robots | policy | n | mean | sd | ideal bound | greedy bound | dqn bound | paper greedy "
        "bound | "
        "paper dqn bound |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const ReportGroup* g : sel) {
        const PaperValue* p = paper_value(g->scenario, g->robots);
        md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", g->robots,
                          g->label, g->n, num(g->mean), num(g->sd), num(g->ideal), num(g->greedy),
                          num(g->dqn), p ? num(p->greedy) : "", p ? num(p->dqn) : "");
    }
    std::set<std::string> present;
    for (const ReportGroup* g : sel) present.insert(g->policy);
    std::vector<std::string> absent;
    for (const char* want : {"greedy", "dqn", "rollout"})
        if (!present.count(want)) absent.emplace_back(want);
    if (!absent.empty())
        md += fmt::format("\nNot in the database (the paper shows them): {}.\n",
                          fmt::join(absent, ", "));
    return md;
}

// A data file's comment per label: "# LABEL = policy NAME OPTIONS", from the label's first
// group (`all`: every label; else only those whose group has options).
std::string label_comments(const std::vector<const ReportGroup*>& sel,
                           const std::vector<std::string>& labels, bool all) {
    std::string d;
    for (const auto& l : labels)
        for (const ReportGroup* g : sel)
            if (g->label == l && (all || !g->policy_config.empty())) {
                d += fmt::format("# {} = policy {} {}\n", l, report_cell(g->policy),
                                 report_cell(g->policy_config));
                break;
            }
    return d;
}

// One row per robot count; per label a mean and an sd column.
std::string bar_data(const BarFigure& f, const std::vector<const ReportGroup*>& sel,
                     const std::vector<std::string>& labels) {
    std::string d = fmt::format("# {}\n", f.title) + label_comments(sel, labels, false);
    d += "# robots";
    for (const auto& l : labels) d += fmt::format(" {0}_mean {0}_sd", l);
    d += "\n";
    for (int r : f.robots) {
        bool any = false;
        std::string line = fmt::format("\"{} robots\"", r);
        for (const auto& l : labels) {
            const ReportGroup* hit = nullptr;
            for (const ReportGroup* g : sel)
                if (g->robots == r && g->label == l) hit = g;
            any = any || hit;
            line += hit ? fmt::format(" {} {}", num(hit->mean), num(hit->sd)) : " NaN NaN";
        }
        if (any) d += line + "\n";
    }
    return d;
}

void bar_figure(const BarFigure& f, const std::vector<ReportGroup>& groups, Writer& w,
                std::string& md) {
    std::vector<const ReportGroup*> sel;
    std::vector<std::string> labels;  // in group order: greedy, dqn, rollout, others
    for (const auto& g : groups)
        if (g.scenario == f.scenario &&
            std::find(f.robots.begin(), f.robots.end(), g.robots) != f.robots.end()) {
            sel.push_back(&g);
            if (std::find(labels.begin(), labels.end(), g.label) == labels.end())
                labels.push_back(g.label);
        }
    std::stable_sort(labels.begin(), labels.end(), [&](const std::string& a, const std::string& b) {
        auto rank = [&](const std::string& l) {
            for (const ReportGroup* g : sel)
                if (g->label == l) return policy_rank(g->policy);
            return 3;
        };
        return rank(a) < rank(b);
    });
    md += fmt::format("## {}: {}, {} robots\n\n", f.name, f.scenario, fmt::join(f.robots, " and "));
    if (sel.empty()) {
        md += "*No runs in the database for this figure.*\n\n";
        w.files.missing.emplace_back(f.name);
        return;
    }
    md += bar_table(sel) + fmt::format("\n![{0}]({0}.svg)\n\n", f.name);
    w.text(std::string(f.name) + ".dat", bar_data(f, sel, labels));
    std::string body = fmt::format(
        "set title {}\nset ylabel 'task completion time (time steps)'\nset style data histograms\n"
        "set style histogram errorbars gap 2 lw 1\nset style fill solid 0.6 border -1\nset "
        "boxwidth 0.9\n"
        "set yrange [0:*]\nset offsets 0, 0, graph 0.05, 0\nplot ",
        gp_string(f.title));
    for (std::size_t i = 0; i < labels.size(); ++i)
        body += fmt::format("{}'{}.dat' using {}:{}{} title {} noenhanced", i ? ", " : "", f.name,
                            2 + 2 * i, 3 + 2 * i, i == 0 ? ":xtic(1)" : "", gp_string(labels[i]));
    w.plot(f.name, body + "\n");
}

// The configurations of Figs. 9-11 other than greedy, with their pairs, in report order.
std::vector<const ReportGroup*> paired_groups(const std::vector<ReportGroup>& groups) {
    std::vector<const ReportGroup*> out;
    for (const auto& g : groups)
        for (const auto& f : kBarFigures)
            if (g.pairs > 0 && g.scenario == f.scenario &&
                std::find(f.robots.begin(), f.robots.end(), g.robots) != f.robots.end()) {
                out.push_back(&g);
                break;
            }
    return out;
}

// One row per configuration (scenario, robots), per label the mean paired difference and
// its 95 % interval.
std::string paired_data(const std::vector<const ReportGroup*>& sel,
                        const std::vector<std::string>& labels) {
    std::string d =
        "# T - T_greedy on the same pipelines (same scenario hash, seed and run number): mean "
        "and 95 % t-interval of the mean\n" +
        label_comments(sel, labels, true);
    d += "# configuration";
    for (const auto& l : labels) d += fmt::format(" {0}_mean {0}_lo {0}_hi", l);
    d += "\n";
    std::vector<std::pair<std::string, int>> configs;
    for (const ReportGroup* g : sel)
        if (std::find(configs.begin(), configs.end(), std::pair(g->scenario, g->robots)) ==
            configs.end())
            configs.emplace_back(g->scenario, g->robots);
    for (const auto& [scenario, robots] : configs) {
        d += fmt::format("\"{}, {} robots\"", report_cell(scenario), robots);
        for (const auto& l : labels) {
            const ReportGroup* hit = nullptr;
            for (const ReportGroup* g : sel)
                if (g->scenario == scenario && g->robots == robots && g->label == l) hit = g;
            d += hit ? fmt::format(" {} {} {}", num(hit->diff_mean), num(hit->diff_lo),
                                   num(hit->diff_hi))
                     : " NaN NaN NaN";
        }
        d += "\n";
    }
    return d;
}

// The figure a reader needs beside Figs. 9-11: how far each policy is from greedy on the same
// pipelines, with its uncertainty; and its table over every configuration with pairs.
void paired_figure(const std::vector<ReportGroup>& groups, Writer& w, std::string& md) {
    md +=
        "## paired_diff: difference to greedy on the same pipelines\n\n"
        "T - T_greedy per run, paired by scenario (hash), seed and run number (common random "
        "numbers: the same pipeline); mean, sd and the 95 % t-interval of the mean, mean ± "
        "t(0.975, n - 1) · sd / √n. Negative: faster than greedy.\n\n"
        "| scenario | robots | policy | pairs | mean | T - T_greedy | sd | 95 % interval |\n"
        "|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : groups)
        if (g.pairs > 0)
            md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | [{}, {}] |\n",
                              report_cell(g.scenario), g.robots, g.label, g.pairs, num(g.mean),
                              num(g.diff_mean), num(g.diff_sd), num(g.diff_lo), num(g.diff_hi));
    const std::vector<const ReportGroup*> sel = paired_groups(groups);
    if (sel.empty()) {
        md += "\n*No policy beside greedy on the pipelines of Figs. 9-11.*\n\n";
        w.files.missing.emplace_back("paired_diff");
        return;
    }
    std::vector<std::string> labels;
    for (const ReportGroup* g : sel)
        if (std::find(labels.begin(), labels.end(), g->label) == labels.end())
            labels.push_back(g->label);
    md += "\n![paired_diff](paired_diff.svg)\n\n";
    w.text("paired_diff.dat", paired_data(sel, labels));
    std::string body =
        "set title 'Difference to greedy on the same pipelines (mean, 95 % interval)'\n"
        "set ylabel 'T - T_{greedy} (time steps)'\nset style data histograms\n"
        "set style histogram errorbars gap 2 lw 1\nset style fill solid 0.6 border -1\n"
        "set boxwidth 0.9\nset xzeroaxis lt -1\nset xtics rotate by -20\nplot ";
    for (std::size_t i = 0; i < labels.size(); ++i)
        body += fmt::format("{}'paired_diff.dat' using {}:{}:{}{} title {} noenhanced",
                            i ? ", " : "", 2 + 3 * i, 3 + 3 * i, 4 + 3 * i,
                            i == 0 ? ":xtic(1)" : "", gp_string(labels[i]));
    w.plot("paired_diff", body + "\n");
}

struct Series {
    const BoundSeriesSpec* spec;
    std::map<int, const ReportGroup*> by_robots;
};

std::string bound_rows(const std::vector<Series>& series, const std::vector<ReportGroup>& groups,
                       std::string& md) {
    std::string d =
        "# Fig. 12/13: lower bounds against robots; one block per n_sh (index 0: first series)\n";
    md +=
        "| n_sh | scenario | robots | ideal (2) | greedy (3) | dqn (13) | greedy - dqn | greedy "
        "sim. mean | paper "
        "greedy | paper dqn |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Series& s : series) {
        d += fmt::format("# n_sh = {} ({})\n# robots ideal greedy dqn greedy_minus_dqn\n",
                         s.spec->high_tasks, s.spec->scenario);
        for (const auto& [r, g] : s.by_robots) {
            d += fmt::format("{} {} {} {} {}\n", r, num(g->ideal), num(g->greedy), num(g->dqn),
                             num(g->greedy - g->dqn));
            const ReportGroup* sim = nullptr;
            for (const auto& h : groups)
                if (h.scenario == s.spec->scenario && h.robots == r && h.policy == "greedy")
                    sim = &h;
            const PaperValue* p = paper_value(s.spec->scenario, r);
            md +=
                fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                            s.spec->high_tasks, s.spec->scenario, r, num(g->ideal), num(g->greedy),
                            num(g->dqn), num(g->greedy - g->dqn), sim ? num(sim->mean) : "",
                            p ? num(p->greedy) : "", p ? num(p->dqn) : "");
        }
        d += "\n\n";
    }
    return d;
}

void bound_figures(const std::vector<ReportGroup>& groups, Writer& w, std::string& md) {
    std::vector<Series> series;
    for (const auto& spec : kBoundSeries) {
        Series s{&spec, {}};
        for (const auto& g : groups)
            if (g.scenario == spec.scenario && g.high_tasks == spec.high_tasks &&
                !s.by_robots.count(g.robots))
                s.by_robots[g.robots] = &g;
        if (s.by_robots.size() >= 2) series.push_back(std::move(s));
    }
    md +=
        "## fig12: lower bounds against the robot count (n_sh = 60 and 30)\n\n"
        "## fig13: T_greedy - T_dqn lower bound against the robot count\n\n";
    if (series.empty()) {
        md += "*No sweep over robots for case 1 / case 2 in the database.*\n\n";
        w.files.missing.insert(w.files.missing.end(), {"fig12", "fig13"});
        return;
    }
    w.text("fig12.dat", bound_rows(series, groups, md));
    md += "\n![fig12](fig12.svg)\n\n![fig13](fig13.svg)\n\n";
    std::string b12 =
        "set title 'Fig. 12: lower bounds on the task completion time'\nset xlabel 'number of "
        "robots n_r'\n"
        "set ylabel 'time steps'\nset style data linespoints\nplot ";
    std::string b13 =
        "set title 'Fig. 13: T^{greedy}_{lower} - T^{dqn}_{lower}'\nset xlabel 'number of robots "
        "n_r'\n"
        "set ylabel 'time steps'\nset style data linespoints\nset xzeroaxis\nplot ";
    for (std::size_t si = 0; si < series.size(); ++si) {
        const int n = series[si].spec->high_tasks;
        b12 += fmt::format(
            "{0}'fig12.dat' index {1} using 1:3 title 'greedy (3), n_{{sh}} = {2}' lw 2, "
            "'' index {1} using 1:4 title 'DQN (13), n_{{sh}} = {2}' lw 2, "
            "'' index {1} using 1:2 title 'ideal (2), n_{{sh}} = {2}' lw 2 dt 2",
            si ? ", " : "", si, n);
        b13 += fmt::format("{}'fig12.dat' index {} using 1:5 title 'n_{{sh}} = {}' lw 2",
                           si ? ", " : "", si, n);
    }
    w.plot("fig12", b12 + "\n");
    w.plot("fig13", b13 + "\n");
}

std::string all_groups_table(const std::vector<ReportGroup>& groups) {
    std::string md =
        "## All groups\n\n| scenario | robots | policy | n | mean | sd | ideal | greedy bound | "
        "dqn bound |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : groups)
        md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                          report_cell(g.scenario), g.robots, g.label, g.n, num(g.mean), num(g.sd),
                          num(g.ideal), num(g.greedy), num(g.dqn));
    return md;
}
}  // namespace

ReportFiles write_report(const std::vector<ReportGroup>& groups, const fs::path& out,
                         const std::string& header, const std::optional<fs::path>& gnuplot,
                         const std::vector<ScalingRow>& scaling,
                         const std::vector<FailureRow>& failures, const OptimumSection& optimum) {
    Writer w(out, gnuplot);
    std::string md = header;
    for (const auto& f : kBarFigures) bar_figure(f, groups, w, md);
    paired_figure(groups, w, md);
    bound_figures(groups, w, md);
    // A section's figures; `shown`: each also as an image in report.md.
    auto plots = [&](const std::vector<PlotFile>& files, bool shown) {
        for (const PlotFile& p : files) {
            if (shown) md += fmt::format("![{0}]({0}.svg)\n\n", p.name);
            w.text(p.name + ".dat", p.data);
            w.plot(p.name, p.gnuplot);
        }
    };
    md += scaling_markdown(scaling);
    plots(scaling_plots(scaling), false);
    md += failure_markdown(failures);
    plots(failure_plots(failures), true);
    md += optimum_markdown(optimum);
    plots(optimum_plots(optimum), true);
    md += all_groups_table(groups);
    w.text("report.md", md);
    return w.files;
}

}  // namespace seqalloc::cli
