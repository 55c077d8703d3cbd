#include "app/report_failures.hpp"
#include "app/moments.hpp"
#include "results/db_files.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "app/gnuplot.hpp"
#include "app/report_scaling.hpp"
#include "app/report_text.hpp"
#include "app/run_rows.hpp"
#include "results/campaign_store.hpp"

namespace seqalloc::cli {

namespace {

// The robot-failure scalars (schema version 5), in FailRun::scalars order.
constexpr const char* kFailureScalars[] = {"robot_failures", "repairs",         "tasks_lost",
                                           "tasks_released", "work_lost_steps", "splits",
                                           "split_steps",    "split_max_steps"};
constexpr std::size_t kNumScalars = std::size(kFailureScalars);
// Indices into kFailureScalars.
constexpr std::size_t kFailures = 0, kTasksLost = 2, kWorkLost = 4, kSplits = 5, kSplitSteps = 6,
                      kSplitMax = 7;

// One stored run (the run columns load_runs reads) and what the section needs of it.
struct FailRun : RunRow {
    std::string pipeline;  // every run_param row but the four failure keys, as text
    double mtbf = 0, repair = 0;
    std::string failures = "none", work = "lost";  // a run stored before version 5: none
    double scalars[kNumScalars] = {};
    double bound = NAN;
    bool on() const { return mtbf > 0 || failures != "none"; }
    bool ok() const { return status == "ok"; }
};

constexpr const char* kFailureKeys = "'mtbf', 'failures', 'repair', 'failure_work'";

// Whether any run of the file has failures on (a quick look before reading every run).
bool any_failure_runs(SQLite::Database& db) {
    return db.execAndGet(
                 "SELECT count(*) FROM (SELECT 1 FROM run_param WHERE (name = 'mtbf' AND "
                 "CAST(value AS REAL) > 0) OR (name = 'failures' AND value != 'none') LIMIT 1)")
               .getInt() > 0;
}

std::vector<FailRun> load_runs(SQLite::Database& db, const std::string& campaign,
                               std::map<long long, std::size_t>& index) {
    const std::string scope =
        campaign.empty() ? "1"
                         : "r.run_id IN (SELECT run_id FROM campaign_run WHERE campaign_name = ?1)";
    const RunRowReader rows(
        {&RunRow::run_id, &RunRow::scenario, &RunRow::scenario_hash, &RunRow::robots,
         &RunRow::policy, &RunRow::policy_config, &RunRow::run_number, &RunRow::status,
         &RunRow::completion_time},
        {{"pipeline",
          fmt::format("(SELECT group_concat(x.name || '=' || typeof(x.value) || ':' || x.value, "
                      "';') FROM (SELECT p.name, p.value FROM run_param p WHERE p.run_id = "
                      "r.run_id AND p.name NOT IN ({}) ORDER BY p.name) x)",
                      kFailureKeys)}});
    SQLite::Statement q(db, fmt::format("SELECT {} FROM run r WHERE {} ORDER BY r.run_id",
                                        rows.select("r"), scope));
    if (!campaign.empty()) q.bind(1, campaign);
    std::vector<FailRun> runs = rows.read_all<FailRun>(
        q, [&](FailRun& f) { f.pipeline = rows.extra(q, "pipeline").getString(); });
    for (std::size_t i = 0; i < runs.size(); ++i) index[runs[i].run_id] = i;
    return runs;
}

// The failure keys, scalars and bound of the runs load_runs read (rows of other runs skipped).
void load_details(SQLite::Database& db, std::vector<FailRun>& runs,
                  const std::map<long long, std::size_t>& index) {
    auto each = [&](const std::string& sql, auto&& use) {
        SQLite::Statement q(db, sql);
        while (q.executeStep()) {
            const auto it = index.find(q.getColumn(0).getInt64());
            if (it != index.end()) use(runs[it->second], q);
        }
    };
    each(fmt::format("SELECT run_id, name, value FROM run_param WHERE name IN ({})", kFailureKeys),
         [](FailRun& r, SQLite::Statement& q) {
             const std::string name = q.getColumn(1).getString();
             if (name == "mtbf") r.mtbf = q.getColumn(2).getDouble();
             if (name == "repair") r.repair = q.getColumn(2).getDouble();
             if (name == "failures") r.failures = q.getColumn(2).getString();
             if (name == "failure_work") r.work = q.getColumn(2).getString();
         });
    std::string names;
    for (const char* s : kFailureScalars)
        names += fmt::format("{}'{}'", names.empty() ? "" : ", ", s);
    each(fmt::format("SELECT run_id, name, value FROM scalar WHERE name IN ({})", names),
         [](FailRun& r, SQLite::Statement& q) {
             const std::string name = q.getColumn(1).getString();
             for (std::size_t i = 0; i < kNumScalars; ++i)
                 if (name == kFailureScalars[i]) r.scalars[i] = q.getColumn(2).getDouble();
         });
    each("SELECT run_id, value FROM lower_bound WHERE name = 'failure'",
         [](FailRun& r, SQLite::Statement& q) { r.bound = q.getColumn(1).getDouble(); });
}

// The no-failure runs by pipeline: (other parameters, policy, options, robots, run number).
using PipelineKey = std::tuple<std::string, std::string, std::string, int, long long>;
PipelineKey pipeline_key(const FailRun& r) {
    return {r.pipeline, r.policy, r.policy_config, r.robots, r.run_number};
}

// One row from the runs of one failure configuration, paired with the no-failure runs.
FailureRow make_row(const std::vector<const FailRun*>& runs,
                    const std::map<PipelineKey, const FailRun*>& base) {
    const FailRun& first = *runs.front();
    FailureRow row;
    row.scenario = first.scenario;
    row.scenario_hash = first.scenario_hash;
    row.policy = first.policy;
    row.policy_config = first.policy_config;
    row.label =
        first.policy + (first.policy_config.empty() ? "" : " [" + first.policy_config + "]");
    row.failures = first.failures;
    row.work = first.work;
    row.mtbf = first.mtbf;
    row.repair = first.repair;
    row.robots = first.robots;
    Moments t, d, b, bound;
    double sums[kNumScalars] = {};
    for (const FailRun* r : runs) {
        ++row.runs;
        row.failed += r->status == "failed";
        for (std::size_t i = 0; i < kNumScalars; ++i) sums[i] += r->scalars[i];
        row.split_max = std::max(row.split_max, r->scalars[kSplitMax]);
        if (std::isfinite(r->bound)) bound.add(r->bound);
        if (!r->ok()) continue;
        t.add(r->completion_time);
        const auto it = base.find(pipeline_key(*r));
        if (it != base.end() && it->second->ok()) {
            d.add(r->completion_time - it->second->completion_time);
            b.add(it->second->completion_time);
        }
    }
    const double n = static_cast<double>(row.runs);
    row.ok = t.n;
    set_paired(row, t, d, b);
    row.failures_run = sums[kFailures] / n;
    row.tasks_lost = sums[kTasksLost] / n;
    row.work_lost = sums[kWorkLost] / n;
    row.splits = sums[kSplits] / n;
    row.split_mean = sums[kSplits] > 0 ? sums[kSplitSteps] / sums[kSplits] : 0.0;
    row.bound = bound.n ? bound.mean() : NAN;
    return row;
}

std::string fixed(double v, int digits) {
    return fmt::format("{:.{}f}", v, digits);
}

}  // namespace

std::vector<FailureRow> load_failure_rows(const std::string& db_path, const std::string& campaign) {
    const auto opened = open_read_only(db_path);
    SQLite::Database& db = *opened;
    if (!campaign.empty() && !has_campaign_links(db)) return {};
    if (!any_failure_runs(db)) return {};
    std::map<long long, std::size_t> index;
    std::vector<FailRun> runs = load_runs(db, campaign, index);
    load_details(db, runs, index);
    // The no-failure runs by pipeline (the first stored one of each), the others by
    // configuration (as the summary view groups).
    std::map<PipelineKey, const FailRun*> base;
    std::map<std::tuple<std::string, std::string, std::string, std::string, int>,
             std::vector<const FailRun*>>
        configs;
    for (const FailRun& r : runs) {
        if (!r.on())
            base.emplace(pipeline_key(r), &r);
        else
            configs[{r.scenario, r.scenario_hash, r.policy, r.policy_config, r.robots}].push_back(
                &r);
    }
    std::vector<FailureRow> rows;
    for (const auto& [key, group] : configs) rows.push_back(make_row(group, base));
    std::sort(rows.begin(), rows.end(), [](const FailureRow& a, const FailureRow& b) {
        return std::tuple(a.scenario, a.robots, policy_rank(a.policy), a.policy, a.policy_config,
                          a.failures, a.work, a.repair, a.mtbf, a.scenario_hash) <
               std::tuple(b.scenario, b.robots, policy_rank(b.policy), b.policy, b.policy_config,
                          b.failures, b.work, b.repair, b.mtbf, b.scenario_hash);
    });
    return rows;
}

std::string failure_markdown(const std::vector<FailureRow>& rows) {
    if (rows.empty()) return "";
    std::string md =
        "## Robot failures\n\n"
        "Every configuration with robot failures on (`mtbf` > 0 or a `failures` list; "
        "docs/model.md). *failed*: runs with status `failed` (a task lost, or every robot failed "
        "for good). *completion*: mean ± sd over the *ok* runs (a failed or timed-out run has no "
        "completion time). *diff*: completion − the no-failure run on the same pipeline (same run "
        "number, policy and options, robots and every other scenario parameter), mean ± sd over "
        "the *pairs* (both ok); *no failure*: those runs' mean. Failures, tasks lost, work lost "
        "(time steps of task work undone) and splits: per run, over every run. *split*: the mean "
        "duration of a split (time steps) and the longest. *bound*: the expected-value lower "
        "bound with failures (docs/model.md), blank where none is stored.\n\n"
        "| scenario | robots | policy | mtbf | repair | failures | work | runs | failed | "
        "completion | no failure | diff | pairs | failures/run | tasks lost/run | work lost/run | "
        "splits/run | split mean | split max | bound |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const FailureRow& r : rows) {
        const std::string share = fmt::format(
            "{} ({}%)", r.failed,
            fixed(100.0 * static_cast<double>(r.failed) / static_cast<double>(r.runs), 1));
        md += fmt::format(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} "
            "| {} | {} | {} |\n",
            report_cell(r.scenario), r.robots, report_cell(r.label), r.mtbf, r.repair,
            report_cell(r.failures), report_cell(r.work), r.runs, share,
            r.ok ? fixed(r.mean, 1) + " ± " + fixed(r.sd, 1) : "",
            r.paired ? fixed(r.base_mean, 1) : "",
            r.paired ? fixed(r.diff, 1) + " ± " + fixed(r.diff_sd, 1) : "", r.paired,
            fixed(r.failures_run, 2), fixed(r.tasks_lost, 2), fixed(r.work_lost, 1),
            fixed(r.splits, 2), fixed(r.split_mean, 1), fixed(r.split_max, 1),
            std::isnan(r.bound) ? "" : fixed(r.bound, 1));
    }
    return md + "\n";
}

std::vector<FailurePlot> failure_plots(const std::vector<FailureRow>& rows) {
    // Per policy (and options): one series per (scenario, robots, repair, work), drawn failures.
    std::vector<std::string> policies;
    std::map<std::string, std::map<std::tuple<std::string, int, double, std::string>,
                                   std::vector<const FailureRow*>>>
        series;
    for (const FailureRow& r : rows) {
        if (r.failures != "none" || r.mtbf <= 0 || r.ok == 0) continue;
        if (!series.count(r.label)) policies.push_back(r.label);
        series[r.label][{r.scenario, r.robots, r.repair, r.work}].push_back(&r);
    }
    std::vector<FailurePlot> out;
    for (const std::string& policy : policies) {
        const std::string name = fmt::format("failure_mtbf_{}", out.size() + 1);
        std::string data =
            "# completion time (ok runs) against mtbf: " + report_cell(policy) + "\n";
        std::string plot;
        std::size_t block = 0;
        for (const auto& [key, points] : series[policy]) {
            if (points.size() < 2) continue;
            const auto& [scenario, robots, repair, work] = key;
            const std::string title =
                fmt::format("{}, {} robots{}{}", scenario, robots,
                            repair > 0 ? fmt::format(", repair {}", repair) : "",
                            work == "kept" ? ", work kept" : "");
            data += fmt::format("# {}\n# mtbf mean sd no_failure_mean\n", report_cell(title));
            for (const FailureRow* p : points)
                data += fmt::format("{} {} {} {}\n", p->mtbf, fixed(p->mean, 2), fixed(p->sd, 2),
                                    p->paired ? fixed(p->base_mean, 2) : "NaN");
            data += "\n\n";
            plot += (plot.empty() ? "" : ", ") +
                    fmt::format(
                        "'{}.dat' index {} using 1:2:3 with "
                        "yerrorlines title ",
                        name, block++) +
                    gp_string(title) + " noenhanced";
        }
        if (block == 0) continue;
        out.push_back({name, data,
                       "set title " + gp_string("Completion time against mtbf: " + policy) +
                           " noenhanced\nset logscale x\nset xlabel 'mtbf (time steps)'\nset "
                           "ylabel 'task completion time (time steps)'\nplot " +
                           plot + "\n"});
    }
    return out;
}

}  // namespace seqalloc::cli
