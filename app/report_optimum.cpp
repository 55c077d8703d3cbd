#include "app/report_optimum.hpp"
#include "results/db_files.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "app/gnuplot.hpp"
#include "app/moments.hpp"
#include "app/report_scaling.hpp"
#include "app/report_text.hpp"
#include "app/run_rows.hpp"
#include "results/campaign_store.hpp"

namespace seqalloc::cli {

namespace {

// A completion time within this of a bound or an optimum is at it.
constexpr double kTie = 1e-9;

// One ok run (the run columns load_runs reads) and what the section needs of it.
struct OptRun : RunRow {
    int segments = 0;
    double instance = NAN;  // lower_bound `instance`, NaN when the run has none
    bool proven = false;    // scalar `proven` = 1 (optimum runs)
};

// Whether the file has the tables of schema version 3 on that the section reads directly
// (not the views `lower_bound` and `scalar`: a UNION ALL of every name, which a join on
// (run_id, name) cannot search by the key of lower_bound_extra / scalar_extra).
bool has_direct_tables(SQLite::Database& db) {
    return db.execAndGet(
                 "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN "
                 "('run_data', 'setup', 'param_set_row', 'lower_bound_extra', 'scalar_extra')")
               .getInt() == 5;
}

// Whether the file has an `instance` bound or an optimum run at all (stops at the first).
bool any_rows(SQLite::Database& db) {
    return db.execAndGet(
                 "SELECT EXISTS (SELECT 1 FROM lower_bound_extra WHERE name = 'instance') OR "
                 "EXISTS (SELECT 1 FROM setup WHERE policy = 'optimum')")
               .getInt() != 0;
}

// Both queries' runs (r) with their setup (s) and its n_s (seg.value, NULL: none stored).
constexpr const char* kRunSetup = "FROM run_data r JOIN setup s ON s.setup_id = r.setup_id ";
constexpr const char* kSegments =
    "LEFT JOIN param_set_row seg ON seg.param_set_id = s.param_set_id AND seg.name = 'segments' ";

// The runs in scope: all, or those of one campaign (bound as ?1).
std::string scope(const std::string& campaign) {
    return campaign.empty()
               ? "1"
               : "r.run_id IN (SELECT run_id FROM campaign_run WHERE campaign_name = ?1)";
}

// The ok runs of the setups on the pipelines of an optimum run (same scenario hash and seed):
// table B's runs. Other runs are never read one by one (table A is summed in SQL).
std::vector<OptRun> load_runs(SQLite::Database& db, const std::string& campaign) {
    const RunRowReader rows(
        {&RunRow::run_id, &RunRow::scenario, &RunRow::scenario_hash, &RunRow::seed, &RunRow::robots,
         &RunRow::policy, &RunRow::policy_config, &RunRow::run_number, &RunRow::completion_time},
        {{"segments", "seg.value"}, {"instance", "li.value"}, {"proven", "pr.value"}});
    SQLite::Statement q(
        db, fmt::format(
                "SELECT {} {}{}"
                "LEFT JOIN lower_bound_extra li ON li.run_id = r.run_id AND li.name = 'instance' "
                "LEFT JOIN scalar_extra pr ON pr.run_id = r.run_id AND pr.name = 'proven' "
                "WHERE r.status = 'ok' AND s.setup_id IN (SELECT x.setup_id FROM setup x JOIN "
                "setup o ON o.scenario_hash = x.scenario_hash AND o.seed = x.seed "
                "WHERE o.policy = 'optimum') AND {} ORDER BY r.run_id",
                rows.select("r", "s"), kRunSetup, kSegments, scope(campaign)));
    if (!campaign.empty()) q.bind(1, campaign);
    return rows.read_all<OptRun>(q, [&](OptRun& r) {
        r.segments = rows.extra(q, "segments").getInt();
        const SQLite::Column instance = rows.extra(q, "instance");
        if (!instance.isNull()) r.instance = instance.getDouble();
        r.proven = rows.extra(q, "proven").getDouble() == 1.0;
    });
}

// A pipeline: the same scenario (hash), seed and run number give the same loads.
using PipelineKey = std::tuple<std::string, long long, long long>;
PipelineKey pipeline(const OptRun& r) {
    return {r.scenario_hash, r.seed, r.run_number};
}

// The optimum run of each pipeline: a proven one first, then the shortest, then the first.
std::map<PipelineKey, const OptRun*> best_optima(const std::vector<OptRun>& runs) {
    std::map<PipelineKey, const OptRun*> best;
    for (const OptRun& r : runs) {
        if (r.policy != kOptimumPolicy) continue;
        const OptRun*& b = best[pipeline(r)];
        if (!b || std::tuple(!r.proven, r.completion_time, r.run_id) <
                      std::tuple(!b->proven, b->completion_time, b->run_id))
            b = &r;
    }
    return best;
}

// The report's order, the optimum last.
int optimum_rank(const std::string& p) {
    return p == kOptimumPolicy ? 4 : policy_rank(p);
}

// What both tables' rows begin with, from the configuration's first run.
template <class Row>
Row config_row(const OptRun& first) {
    Row row;
    row.scenario = first.scenario;
    row.scenario_hash = first.scenario_hash;
    row.policy = first.policy;
    row.policy_config = first.policy_config;
    row.label = config_label(first.policy, first.policy_config);
    row.robots = first.robots;
    row.segments = first.segments;
    return row;
}

template <class Row>
void sort_rows(std::vector<Row>& rows) {
    auto key = [](const Row& r) {
        return std::tuple(r.scenario, r.robots, r.segments, optimum_rank(r.policy), r.policy,
                          r.policy_config, r.scenario_hash);
    };
    std::sort(rows.begin(), rows.end(),
              [&](const Row& a, const Row& b) { return key(a) < key(b); });
}

// Table A, summed per setup in SQL and added up per configuration (a configuration's runs
// may have several setups: seeds, plugin versions).
std::vector<InstanceGapRow> load_instance_rows(SQLite::Database& db, const std::string& campaign) {
    const RunRowReader reader(
        {&RunRow::scenario, &RunRow::scenario_hash, &RunRow::robots, &RunRow::policy,
         &RunRow::policy_config},
        {{"segments", "seg.value"},
         {"runs", "count(*)"},
         {"completion_sum", "sum(r.completion_time)"},
         {"bound_sum", "sum(li.value)"},
         {"pct_sum",
          "total(CASE WHEN li.value != 0 THEN 100.0 * (r.completion_time - li.value) / "
          "li.value END)"},
         {"pct_n", "count(CASE WHEN li.value != 0 THEN 1 END)"},
         {"at_bound", fmt::format("sum(r.completion_time <= li.value + {})", kTie)}});
    SQLite::Statement q(
        db,
        fmt::format("SELECT {} {}"
                    "JOIN lower_bound_extra li ON li.run_id = r.run_id AND li.name = 'instance' "
                    "{}WHERE r.status = 'ok' AND {} GROUP BY s.setup_id ORDER BY s.setup_id",
                    reader.select("r", "s"), kRunSetup, kSegments, scope(campaign)));
    if (!campaign.empty()) q.bind(1, campaign);
    struct Sums {
        InstanceGapRow row;
        double completion = 0, bound = 0, pct = 0;
        long long pct_n = 0, at = 0;
    };
    std::map<std::tuple<std::string, std::string, std::string, std::string, int>, Sums> configs;
    while (q.executeStep()) {
        OptRun head;
        static_cast<RunRow&>(head) = reader.read(q);
        head.segments = reader.extra(q, "segments").getInt();
        Sums& c = configs[{head.scenario, head.scenario_hash, head.policy, head.policy_config,
                           head.robots}];
        if (c.row.runs == 0) c.row = config_row<InstanceGapRow>(head);
        c.row.runs += reader.extra(q, "runs").getInt64();
        c.completion += reader.extra(q, "completion_sum").getDouble();
        c.bound += reader.extra(q, "bound_sum").getDouble();
        c.pct += reader.extra(q, "pct_sum").getDouble();
        c.pct_n += reader.extra(q, "pct_n").getInt64();
        c.at += reader.extra(q, "at_bound").getInt64();
    }
    std::vector<InstanceGapRow> rows;
    for (auto& [key, c] : configs) {
        const auto n = static_cast<double>(c.row.runs);
        c.row.mean = c.completion / n;
        c.row.bound = c.bound / n;
        c.row.gap = (c.completion - c.bound) / n;
        c.row.gap_pct = c.pct_n ? c.pct / static_cast<double>(c.pct_n) : NAN;
        c.row.at_bound = 100.0 * static_cast<double>(c.at) / n;
        rows.push_back(std::move(c.row));
    }
    return rows;
}

// Table B's row of one configuration; pairs = 0 when no run has an optimum run.
OptimumGapRow optimum_row(const std::vector<const OptRun*>& runs,
                          const std::map<PipelineKey, const OptRun*>& best) {
    OptimumGapRow row = config_row<OptimumGapRow>(*runs.front());
    Moments opt, c, g, p, inst, tight;
    long long optimal = 0;
    for (const OptRun* r : runs) {
        const auto it = best.find(pipeline(*r));
        if (it == best.end()) continue;
        const OptRun& o = *it->second;
        opt.add(o.completion_time);
        c.add(r->completion_time);
        if (!std::isnan(r->instance)) {
            inst.add(r->instance);
            tight.add(o.completion_time - r->instance);
        }
        if (!o.proven) continue;
        g.add(r->completion_time - o.completion_time);
        if (o.completion_time != 0)
            p.add(100.0 * (r->completion_time - o.completion_time) / o.completion_time);
        optimal += r->completion_time <= o.completion_time + kTie;
    }
    row.pairs = c.n;
    row.proven = g.n;
    row.optimum = opt.mean();
    row.mean = c.mean();
    row.gap = g.n ? g.mean() : NAN;
    row.gap_pct = p.n ? p.mean() : NAN;
    row.optimal = g.n ? 100.0 * static_cast<double>(optimal) / static_cast<double>(g.n) : NAN;
    row.instance = inst.n ? inst.mean() : NAN;
    row.tightness = tight.n ? tight.mean() : NAN;
    return row;
}

// `v` to `digits` decimals by SQLite's own round(), so that a cell reads as in
// optimum_table.sql whatever the SQLite version: near a half (a mean of 20 runs, 297.45, is
// 297.44999999999993 as a double) versions differ, and they differ from printf's nearest.
std::string fixed(double v, int digits) {
    if (std::isnan(v)) return "";
    thread_local SQLite::Database mem(":memory:", SQLite::OPEN_READWRITE);
    thread_local SQLite::Statement round(mem, "SELECT round(?1, ?2)");
    round.reset();
    round.bind(1, v);
    round.bind(2, digits);
    round.executeStep();
    return fmt::format("{:.{}f}", round.getColumn(0).getDouble(), digits);
}

std::string percent(double v) {
    return std::isnan(v) ? "" : fixed(v, 1) + "%";
}

std::string instance_table(const std::vector<InstanceGapRow>& rows) {
    std::string md =
        "### Gap to the instance bound\n\n"
        "| scenario | scenario hash | robots | n_s | policy | runs | completion | instance bound | "
        "completion / instance | gap | gap % | at bound |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const InstanceGapRow& r : rows)
        // completion / instance: the mean of the per-run ratios, 1 + gap % / 100
        md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                          report_cell(r.scenario), r.scenario_hash.substr(0, 8), r.robots,
                          r.segments, report_cell(r.label), r.runs, fixed(r.mean, 1),
                          fixed(r.bound, 1), fixed(1 + r.gap_pct / 100, 3), fixed(r.gap, 1),
                          fixed(r.gap_pct, 2), percent(r.at_bound));
    return md + "\n";
}

std::string optimum_table(const std::vector<OptimumGapRow>& rows) {
    std::string md =
        "### Gap to the optimum\n\n"
        "| scenario | scenario hash | robots | n_s | policy | pairs | proven | optimum | "
        "completion | gap | gap % | optimal | instance bound | optimum − instance |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const OptimumGapRow& r : rows)
        md +=
            fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                        report_cell(r.scenario), r.scenario_hash.substr(0, 8), r.robots, r.segments,
                        report_cell(r.label), r.pairs, r.proven, fixed(r.optimum, 1),
                        fixed(r.mean, 1), fixed(r.gap, 1), fixed(r.gap_pct, 2), percent(r.optimal),
                        fixed(r.instance, 1), fixed(r.tightness, 1));
    return md + "\n";
}

}  // namespace

OptimumSection load_optimum_section(const std::string& db_path, const std::string& campaign) {
    const auto opened = open_read_only(db_path);
    SQLite::Database& db = *opened;
    if (!has_direct_tables(db) || !any_rows(db)) return {};
    if (!campaign.empty() && !has_campaign_links(db)) return {};
    OptimumSection s;
    s.instance = load_instance_rows(db, campaign);
    const std::vector<OptRun> runs = load_runs(db, campaign);
    const auto best = best_optima(runs);
    std::map<std::tuple<std::string, std::string, std::string, std::string, int>,
             std::vector<const OptRun*>>
        configs;
    for (const OptRun& r : runs)
        configs[{r.scenario, r.scenario_hash, r.policy, r.policy_config, r.robots}].push_back(&r);
    for (const auto& [key, group] : configs) {
        OptimumGapRow b = optimum_row(group, best);
        if (b.pairs > 0) s.optimum.push_back(std::move(b));
    }
    sort_rows(s.instance);
    sort_rows(s.optimum);
    return s;
}

std::string optimum_markdown(const OptimumSection& s) {
    if (s.empty()) return "";
    std::string md =
        "## Distance to the optimum\n\n"
        "Ok runs only. *Gap to the instance bound*: every run with a lower bound `instance` (the "
        "proven bound from its realised loads; runs with failures on have none). *gap*: mean of "
        "completion − bound (time steps); *completion / instance*: mean of the per-run ratio; "
        "*gap %*: mean of (completion − bound) / bound; *at "
        "bound*: the share of runs with completion ≤ bound. *Gap to the optimum*: every run "
        "paired with the `optimum` run (`seqalloc optimum`) of the same scenario hash, seed and "
        "run number (the same loads; a proven one first, then the shortest, when there are "
        "several). *optimum* and *completion*: means over the *pairs*; *gap*, *gap %* and "
        "*optimal* (the share of runs whose completion equals the optimum): over the *proven* "
        "pairs only (the optimum's scalar `proven` = 1), blank without any; *instance bound* "
        "and *optimum − instance* (how tight the bound is): over the pairs whose run has an "
        "instance bound. The `optimum` rows (gap 0) are for reference. "
        "`results/queries/optimum_table.sql` gives the second table.\n\n";
    if (!s.instance.empty()) md += instance_table(s.instance);
    if (!s.optimum.empty()) md += optimum_table(s.optimum);
    return md;
}

std::vector<OptimumPlot> optimum_plots(const OptimumSection& s) {
    // Per robot count: one series per policy label (policy and options), its points by n_s,
    // pooled over the scenarios (cases) of that n_s: the mean over all their proven pairs.
    struct Pooled {
        double pct = 0, steps = 0;  // sums over the proven pairs
        int proven = 0;
        double gap_pct() const { return pct / proven; }
        double gap() const { return steps / proven; }
    };
    std::map<int, std::map<std::string, std::map<int, Pooled>>> figures;
    std::map<std::string, std::set<std::string>> configs;  // label -> full configurations
    for (const OptimumGapRow& r : s.optimum) {
        if (r.policy == kOptimumPolicy || std::isnan(r.gap_pct) || r.proven == 0) continue;
        if (!r.policy_config.empty())
            configs[r.label].insert(fmt::format("{} {}", r.policy, r.policy_config));
        Pooled& p = figures[r.robots][r.label][r.segments];
        p.pct += r.gap_pct * r.proven;
        p.steps += r.gap * r.proven;
        p.proven += r.proven;
    }
    std::vector<OptimumPlot> out;
    for (const auto& [robots, series] : figures) {
        const std::string name = fmt::format("optimum_gap_r{}", robots);
        std::string data = fmt::format(
            "# mean gap to the optimum (%, proven pairs) against n_s, "
            "{} robots\n",
            robots);
        std::string plot;
        std::size_t block = 0;
        for (const auto& [title, points] : series) {
            for (const std::string& c : configs[title])
                data += fmt::format("# {} = policy {}\n", report_cell(title), report_cell(c));
            data += fmt::format("# {}\n# n_s gap_pct gap_steps proven_pairs\n", report_cell(title));
            for (const auto& [segments, p] : points)
                data += fmt::format("{} {} {} {}\n", segments, fixed(p.gap_pct(), 3),
                                    fixed(p.gap(), 2), p.proven);
            data += "\n\n";
            plot += fmt::format("{}'{}.dat' index {} using 1:2 with linespoints lw 2 title ",
                                plot.empty() ? "" : ", ", name, block++) +
                    gp_string(title) + " noenhanced";
        }
        out.push_back(
            {name, data,
             fmt::format("set title 'Mean gap to the optimum, {} robots'\nset xlabel "
                         "'n_s (segments)'\nset ylabel 'gap to the optimum (% of the "
                         "optimum)'\nset yrange [*<0:*]\nset offsets 0, 0, graph 0.05, 0\n"
                         "set key below\nplot {}\n",
                         robots, plot)});
    }
    return out;
}

}  // namespace seqalloc::cli
