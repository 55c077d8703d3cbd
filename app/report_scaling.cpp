#include "app/report_scaling.hpp"
#include "app/moments.hpp"
#include "results/db_files.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "app/run_rows.hpp"
#include "core/campaign/campaign.hpp"
#include "results/campaign_store.hpp"

namespace seqalloc::cli {

namespace {

// One stored run (the run columns load_runs reads) and the figures the tables need.
struct RunFacts : RunRow {
    std::string comm, model;  // model: the `model` option, "" for none
    double loss = 0;
    std::map<std::string, double> scalars;
};

double scalar(const RunFacts& r, const char* name) {
    const auto it = r.scalars.find(name);
    return it == r.scalars.end() ? 0.0 : it->second;
}

// The KEY=VALUE pairs of a stored policy_config ("a=1;b=2"), in order.
std::vector<std::pair<std::string, std::string>> options_of(const std::string& config) {
    std::vector<std::pair<std::string, std::string>> out;
    std::size_t at = 0;
    while (at < config.size()) {
        const std::size_t end = std::min(config.find(';', at), config.size());
        const std::string kv = config.substr(at, end - at);
        const std::size_t eq = kv.find('=');
        out.emplace_back(kv.substr(0, eq), eq == std::string::npos ? "" : kv.substr(eq + 1));
        at = end + 1;
    }
    return out;
}

// The options other than those the table has columns for, "k=v k=v".
std::string other_options(const std::string& config) {
    static const char* const shown[] = {"base", "p0", "partition", "sandbox"};
    std::string out;
    for (const auto& [k, v] : options_of(config))
        if (std::find(std::begin(shown), std::end(shown), k) == std::end(shown))
            out += (out.empty() ? "" : " ") + k + "=" + v;
    return out;
}

constexpr const char* kScalars =
    "'rounds', 'comm_rounds', 'messages_sent', 'bytes', 'round_latency_mean', 'stale_decisions'";

std::vector<RunFacts> load_runs(SQLite::Database& db, const std::string& campaign) {
    const std::string scope =
        "r.status = 'ok' AND (r.policy IN ('greedy', 'dqn') OR (r.policy = 'rollout' AND "
        "';' || r.policy_config || ';' LIKE '%;partition=groups;%'))" +
        std::string(campaign.empty() ? ""
                                     : " AND r.run_id IN (SELECT run_id FROM campaign_run WHERE "
                                       "campaign_name = ?1)");
    const RunRowReader rows(
        {&RunRow::run_id, &RunRow::scenario_hash, &RunRow::robots, &RunRow::run_number,
         &RunRow::policy, &RunRow::policy_config, &RunRow::completion_time, &RunRow::wall_time,
         &RunRow::invalid_actions, &RunRow::decisions, &RunRow::seed},
        {{"comm", "(SELECT value FROM run_param p WHERE p.run_id = r.run_id AND p.name = 'comm')"},
         {"loss_rate",
          "(SELECT value FROM run_param p WHERE p.run_id = r.run_id AND p.name = 'loss_rate')"}});
    SQLite::Statement q(
        db, "SELECT " + rows.select("r") + " FROM run r WHERE " + scope + " ORDER BY r.run_id");
    if (!campaign.empty()) q.bind(1, campaign);
    std::vector<RunFacts> runs = rows.read_all<RunFacts>(q, [&](RunFacts& f) {
        const SQLite::Column comm = rows.extra(q, "comm");
        f.comm = comm.isNull() ? "ideal" : comm.getString();
        f.loss = rows.extra(q, "loss_rate").getDouble();
        f.model = policy_option(f.policy_config, "model");
    });
    std::map<long long, std::size_t> index;
    for (std::size_t i = 0; i < runs.size(); ++i) index[runs[i].run_id] = i;
    SQLite::Statement s(db, fmt::format("SELECT s.run_id, s.name, s.value FROM scalar s JOIN run r "
                                        "ON r.run_id = s.run_id WHERE s.name IN ({}) AND {}",
                                        kScalars, scope));
    if (!campaign.empty()) s.bind(1, campaign);
    while (s.executeStep()) {
        const auto it = index.find(s.getColumn(0).getInt64());
        if (it != index.end())
            runs[it->second].scalars[s.getColumn(1).getString()] = s.getColumn(2).getDouble();
    }
    return runs;
}

// The base runs by (scenario, seed, policy, model, run number): run r of the same pipeline.
using BaseKey = std::tuple<std::string, long long, std::string, std::string, long long>;
using BaseRuns = std::map<BaseKey, const RunFacts*>;

// One row from the runs of one configuration, paired with the base's runs.
ScalingRow make_row(const std::vector<const RunFacts*>& runs, const BaseRuns& base) {
    const RunFacts& first = *runs.front();
    ScalingRow row;
    row.scenario_hash = first.scenario_hash;
    row.base = policy_option(first.policy_config, "base", "greedy");
    row.options = other_options(first.policy_config);
    row.p0 = std::stod(policy_option(first.policy_config, "p0", "0.5"));
    const bool to_end = policy_option(first.policy_config, "score", "") == "completion" ||
                        policy_option(first.policy_config, "preset", "") == "exact";
    row.sandbox = policy_option(first.policy_config, "sandbox", to_end ? "full" : "local");
    row.comm = first.comm;
    row.loss_rate = first.loss;
    row.robots = first.robots;
    Moments t, d, base_t, refused, base_latency;
    double rounds = 0, wall = 0, decisions = 0, latency = 0, stale = 0, comm_rounds = 0, msgs = 0,
           bytes = 0;
    for (const RunFacts* r : runs) {
        t.add(r->completion_time);
        const auto it = base.find({r->scenario_hash, r->seed, row.base, r->model, r->run_number});
        if (it != base.end()) {
            const RunFacts& b = *it->second;
            d.add(r->completion_time - b.completion_time);
            base_t.add(b.completion_time);
            refused.add(static_cast<double>(r->invalid_actions) -
                        static_cast<double>(b.invalid_actions));
            base_latency.add(scalar(b, "round_latency_mean"));
        }
        rounds += scalar(*r, "rounds");
        wall += r->wall_time;
        decisions += static_cast<double>(r->decisions);
        latency += scalar(*r, "round_latency_mean");
        stale += scalar(*r, "stale_decisions");
        comm_rounds += scalar(*r, "comm_rounds");
        msgs += scalar(*r, "messages_sent");
        bytes += scalar(*r, "bytes");
    }
    const double n = static_cast<double>(runs.size());
    row.n = t.n;
    set_paired(row, t, d, base_t);
    row.extra_refused = refused.mean();
    row.rounds = rounds / n;
    row.decisions = rounds > 0 ? decisions / rounds : 0.0;
    row.wall_run_ms = 1e3 * wall / n;
    row.wall_round_us = rounds > 0 ? 1e6 * wall / rounds : 0.0;
    row.wall_decision_us = decisions > 0 ? 1e6 * wall / decisions : 0.0;
    row.latency = latency / n;
    row.base_latency = base_latency.mean();
    row.stale = stale / n;
    row.messages = comm_rounds > 0 ? msgs / comm_rounds : 0.0;
    row.bytes = comm_rounds > 0 ? bytes / comm_rounds : 0.0;
    return row;
}

std::string fixed(double v, int digits) {
    return fmt::format("{:.{}f}", v, digits);
}

}  // namespace

std::string policy_option(const std::string& config, const std::string& key,
                          const std::string& fallback) {
    for (const auto& [k, v] : options_of(config))
        if (k == key) return v;
    return fallback;
}

std::string config_label(const std::string& policy, const std::string& config) {
    std::vector<std::string> parts;
    for (const auto& [k, v] : options_of(config)) {
        if (k == "base")
            parts.push_back("base " + v);
        else if (is_file_option(k))
            parts.push_back((k == "model" ? std::string("model") : k) + " " +
                            std::filesystem::path(v).stem().string());
        else
            parts.push_back(k + "=" + v);
    }
    return parts.empty() ? policy : fmt::format("{} ({})", policy, fmt::join(parts, ", "));
}

std::vector<ScalingRow> load_scaling_rows(const std::string& db_path, const std::string& campaign) {
    const auto opened = open_read_only(db_path);
    SQLite::Database& db = *opened;
    if (!campaign.empty() && !has_campaign_links(db)) return {};
    const std::vector<RunFacts> runs = load_runs(db, campaign);
    // The base runs by (scenario, policy, run number): the first stored one of each.
    BaseRuns base;
    std::map<std::tuple<std::string, long long, std::string, int>, std::vector<const RunFacts*>>
        configs;
    for (const RunFacts& r : runs) {
        if (r.policy != "rollout")
            base.emplace(BaseKey(r.scenario_hash, r.seed, r.policy, r.model, r.run_number), &r);
        else
            configs[{r.scenario_hash, r.seed, r.policy_config, r.robots}].push_back(&r);
    }
    std::vector<ScalingRow> rows;
    for (const auto& [key, group] : configs) rows.push_back(make_row(group, base));
    std::sort(rows.begin(), rows.end(), [](const ScalingRow& a, const ScalingRow& b) {
        return std::tie(a.comm, a.loss_rate, a.base, a.options, a.sandbox, a.robots, a.p0) <
               std::tie(b.comm, b.loss_rate, b.base, b.options, b.sandbox, b.robots, b.p0);
    });
    return rows;
}

std::string scaling_markdown(const std::vector<ScalingRow>& rows) {
    if (rows.empty()) return "";
    auto key = [](const ScalingRow& r) {
        return fmt::format("| {} | {} | {}{} | {} | {} | {} |", r.comm, r.loss_rate, r.base,
                           r.options.empty() ? "" : " (" + r.options + ")", r.sandbox, r.robots,
                           r.p0);
    };
    std::string md =
        "## Partitioned rollout (§V-B, Fig. 14)\n\n"
        "Rollout with `partition=groups`: each robot of a round improves with probability p0, "
        "else follows the base. *diff*: rollout − base on the same pipelines (run r of both; mean "
        "± sd over the *paired* runs; negative = faster). *extra refusals*: proposals the engine "
        "refused a run, less the base's on the same pipeline (mostly tasks an earlier group "
        "took). *stale*: decisions without an expected state or an action of the robot's own "
        "group.\n\n"
        "| comm | loss | base | sandbox | robots | p0 | n | completion | base | diff | paired | "
        "extra refusals | stale |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const ScalingRow& r : rows)
        md += fmt::format("{} {} | {} ± {} | {} | {} | {} | {} | {} |\n", key(r), r.n,
                          fixed(r.mean, 1), fixed(r.sd, 1), r.paired ? fixed(r.base_mean, 1) : "",
                          r.paired ? fixed(r.diff, 1) + " ± " + fixed(r.diff_sd, 1) : "", r.paired,
                          r.paired ? fixed(r.extra_refused, 1) : "", fixed(r.stale, 1));
    md +=
        "\nWhat it costs: wall time (of the runs as they ran: a campaign's threads share the "
        "machine), round latency in simulated time steps and the messages of the partitioned "
        "rounds beside the base's unpartitioned ones (comm chain | aloha).\n\n"
        "| comm | loss | base | sandbox | robots | p0 | rounds a run | decisions a round | ms a "
        "run | µs a round | µs a decision | latency | base latency | messages a round | bytes a "
        "round |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const ScalingRow& r : rows) {
        const bool comm = r.comm != "ideal";  // ideal rounds send no messages
        md += fmt::format("{} {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", key(r),
                          fixed(r.rounds, 0), fixed(r.decisions, 2), fixed(r.wall_run_ms, 1),
                          fixed(r.wall_round_us, 1), fixed(r.wall_decision_us, 1),
                          comm ? fixed(r.latency, 3) : "",
                          comm && r.paired ? fixed(r.base_latency, 3) : "",
                          comm ? fixed(r.messages, 1) : "", comm ? fixed(r.bytes, 0) : "");
    }
    return md + "\n";
}

std::vector<ScalingPlot> scaling_plots(const std::vector<ScalingRow>& rows) {
    // Ideal rounds, paper preset: one series per (base, sandbox, p0) against the robot count.
    struct Series {
        std::string base, sandbox;
        double p0;
        bool operator==(const Series&) const = default;
    };
    std::vector<Series> series;
    std::set<int> robots;
    // The paper preset: no option beyond the base's model.
    auto plotted = [](const ScalingRow& r) {
        const bool preset = r.options.empty() || (r.options.rfind("model=", 0) == 0 &&
                                                  r.options.find(' ') == std::string::npos);
        return r.comm == "ideal" && preset && (r.sandbox == "local" || r.p0 == 1.0);
    };
    for (const ScalingRow& r : rows)
        if (plotted(r)) {
            const Series s{r.base, r.sandbox, r.p0};
            if (std::find(series.begin(), series.end(), s) == series.end()) series.push_back(s);
            robots.insert(r.robots);
        }
    if (series.empty()) return {};
    auto data = [&](const char* what, auto value) {
        std::string d = fmt::format("# {} against n_r (ideal rounds, paper preset)\nrobots", what);
        for (const Series& s : series)
            d += s.sandbox == "local"
                     ? fmt::format(" \"{} p0={}\"", s.base, s.p0)
                     : fmt::format(" \"{} one group ({} sandbox)\"", s.base, s.sandbox);
        d += "\n";
        for (int n : robots) {
            d += std::to_string(n);
            for (const Series& s : series) {
                const ScalingRow* hit = nullptr;
                for (const ScalingRow& r : rows)
                    if (plotted(r) && r.robots == n && Series{r.base, r.sandbox, r.p0} == s)
                        hit = &r;
                d += hit ? fmt::format(" {:.6g}", value(*hit)) : std::string(" NaN");
            }
            d += "\n";
        }
        return d;
    };
    // A little room either side of the robot counts present (log x).
    const std::string plot = fmt::format(
        "set logscale x\nset xrange [{}:{}]\nset xlabel 'robots n_r'\nplot for [i=2:{}] "
        "'{{}}.dat' using 1:i with linespoints title columnheader(i)\n",
        0.8 * *robots.begin(), 1.25 * *robots.rbegin(), series.size() + 1);
    return {
        {"scaling_diff",
         data("completion time, rollout - base (paired)",
              [](const ScalingRow& r) { return r.paired ? r.diff : NAN; }),
         "set title 'Partitioned rollout: completion time minus the base'\nset ylabel "
         "'time steps'\n" +
             fmt::format(fmt::runtime(plot), "scaling_diff")},
        {"scaling_wall",
         data("wall time a decision, µs", [](const ScalingRow& r) { return r.wall_decision_us; }),
         "set title 'Partitioned rollout: wall time a decision'\nset logscale y\nset "
         "ylabel 'µs'\n" +
             fmt::format(fmt::runtime(plot), "scaling_wall")}};
}

}  // namespace seqalloc::cli
