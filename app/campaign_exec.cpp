#include "app/campaign_exec.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <exception>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "core/base/streams.hpp"
#include "results/merge.hpp"

namespace seqalloc::cli {

Job PreparedCampaign::job_of(std::size_t run_index) const {
    const CampaignRun r = campaign.runs.locate(run_index);
    return Job{point_scenario[r.point], point_policy[r.point], r.run_number};
}

namespace {

// The point's plugin, opened now: its index in p.libraries, -1 when an optional one is missing.
int open_library(PreparedCampaign& p, const CampaignPoint& pt, const std::string& file) {
    try {
        p.libraries.push_back(
            std::make_unique<PolicyLibrary>(PolicyLibrary::open(pt.policy_resolved)));
        return static_cast<int>(p.libraries.size()) - 1;
    } catch (const PluginError& e) {
        const std::string policy = keys::escaped(pt.policy);
        if (!pt.policy_optional)
            throw PluginError(fmt::format(
                "campaign file {}: policy {}: {} (mark it optional as '{}?' to skip it when "
                "missing)",
                keys::escaped(file, 4096), policy, e.what(), policy));
        p.missing_policies.push_back(fmt::format("{} ({})", policy, keys::escaped(e.what(), 4096)));
        return -1;
    }
}

// The point's policy (plugin `lib` + options), created and started now (with `start`; else
// its options checked against the declarations only): its index in p.policies, -1 when an
// optional one cannot be created.
int add_spec(PreparedCampaign& p, const CampaignPoint& pt, int lib, const std::string& file,
             bool start) {
    PolicySpec spec;
    spec.library = p.libraries[static_cast<std::size_t>(lib)].get();
    for (const auto& [k, v] : pt.policy_options_resolved) spec.config.values[k] = v;
    spec.config_text = pt.policy_config_text;
    try {
        if (start)
            probe_policy(spec, pt.scenario);  // fail now, not in a worker
        else
            (void)spec.library->checked(spec.config, kOptionRun);
        p.policy_params.push_back(policy_file_params(*spec.library, spec.config));
        p.policies.push_back(std::move(spec));
        return static_cast<int>(p.policies.size()) - 1;
    } catch (const std::exception& e) {
        const std::string policy = keys::escaped(pt.policy),
                          options = keys::escaped(pt.policy_config_text, 4096);
        if (!pt.policy_optional)
            throw PluginError(fmt::format("campaign file {}, [{}]: policy {} with options '{}': {}",
                                          keys::escaped(file, 4096), keys::escaped(pt.experiment),
                                          policy, options, e.what()));
        p.missing_policies.push_back(fmt::format("{} with options '{}' ({})", policy, options,
                                                 keys::escaped(e.what(), 4096)));
        return -1;
    }
}

}  // namespace

PreparedCampaign prepare_campaign(const std::string& file, Shard shard, bool start_policies) {
    return prepare_campaign(load_campaign(file), shard, start_policies);
}

PreparedCampaign prepare_campaign(Campaign campaign, Shard shard, bool start_policies) {
    PreparedCampaign p;
    p.campaign = std::move(campaign);
    const std::string file = p.campaign.path;
    p.shard = shard;
    const Campaign& c = p.campaign;

    std::map<std::string, int> lib_index;   // policy (resolved) -> index, -1 when missing
    std::map<std::string, int> scen_index;  // every key as text -> index
    std::map<std::pair<int, std::string>, int> spec_index;
    for (const CampaignPoint& pt : c.points) {
        // Scenario: one per distinct set of stored values (the communication keys count even
        // when comm = ideal, where the scenario's identity leaves them out).
        std::string stext;
        for (const auto& [k, v] : pt.scenario.params()) stext += k + "=" + v + "\n";
        for (const auto& [k, v] : comm::params(pt.scenario.comm)) stext += k + "=" + v + "\n";
        auto [sit, snew] = scen_index.emplace(stext, static_cast<int>(p.scenarios.size()));
        if (snew) {
            p.scenarios.push_back(pt.scenario);
            p.scenario_hashes.push_back(pt.scenario.hash());
            p.scenario_params.push_back(stored_params(pt.scenario));
            p.bounds.push_back(lower_bounds(pt.scenario.info(), pt.scenario.failure_plan()));
        }
        p.point_scenario.push_back(sit->second);

        // Plugin, then policy spec (plugin + options); -1 when an optional policy is unavailable.
        auto lit = lib_index.find(pt.policy_resolved);
        if (lit == lib_index.end())
            lit = lib_index.emplace(pt.policy_resolved, open_library(p, pt, file)).first;
        if (lit->second < 0) {
            p.point_policy.push_back(-1);
            continue;
        }
        const auto skey = std::make_pair(lit->second, pt.policy_config_text);
        auto pit = spec_index.find(skey);
        if (pit == spec_index.end())
            pit =
                spec_index.emplace(skey, add_spec(p, pt, lit->second, file, start_policies)).first;
        p.point_policy.push_back(pit->second);
    }
    p.in_scope = RunIndexSet(c.runs.size());
    c.runs.for_each_segment([&](std::size_t point, std::size_t start, std::size_t count) {
        const bool available = p.point_policy[point] >= 0;
        for (std::size_t i = start; i < start + count; ++i) {
            if (!in_shard(i, shard)) continue;
            if (available)
                p.in_scope.insert(i);
            else
                ++p.runs_unavailable;
        }
    });
    return p;
}

void check_stream_layout(const Campaign& campaign, const std::string& db) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(db, ec) || std::filesystem::file_size(db, ec) == 0)
        return;
    try {
        check_result_db(db);
    } catch (const std::runtime_error& e) {
        throw InputError(fmt::format("--db {}", e.what()));
    }
    SQLite::Database ro(db, SQLite::OPEN_READONLY);
    if (!has_campaign_links(ro)) return;
    const int stored = stored_stream_layout(ro, campaign.name);
    if (stored != 0 && stored != kStreamLayout)
        throw InputError(fmt::format(
            "--db {}: campaign {} was started with stream layout {} (run_param streams), this "
            "seqalloc uses layout {}: resuming would mix them; run it into another --db",
            keys::escaped(db, 4096), keys::escaped(campaign.name), stored, kStreamLayout));
}

CampaignWriter::CampaignWriter(const PreparedCampaign& prep, ResultStore& store,
                               const std::string& command_line)
    : prep_(prep),
      store_(store),
      links_((ensure_campaign_schema(store.db()), store.db())),
      uncaught_(std::uncaught_exceptions()) {
    // Resuming: each run is looked up (its key is its identity), so nothing grows with the
    // number of stored runs; a campaign with none stored yet computes no key.
    const bool any_stored = any_stored_runs(store.db(), prep.campaign.name);
    todo_ = RunIndexSet(prep.campaign.runs.size());
    for (std::size_t i : prep.in_scope) {
        if (any_stored && links_.has(prep.campaign.name, prep.campaign.runs[i].key))
            ++skipped_;
        else
            todo_.insert(i);
    }
    info_.name = prep.campaign.name;
    info_.kind = "campaign";
    info_.command_line = command_line;
    info_.source_text = prep.campaign.text;
}

CampaignWriter::~CampaignWriter() {
    if (std::uncaught_exceptions() > uncaught_) {
        tx_.reset();  // rolls back: nothing half-written
        return;
    }
    try {
        flush();
    } catch (...) {
    }
}

void CampaignWriter::add(std::size_t run_index, const RunResult& result, double wall_time_s,
                         double instance_bound) {
    const CampaignRun& run = prep_.campaign.runs[run_index];
    const CampaignPoint& pt = prep_.campaign.points[run.point];
    const auto s = static_cast<std::size_t>(prep_.point_scenario[run.point]);
    const auto p = static_cast<std::size_t>(prep_.point_policy[run.point]);
    if (!tx_) {
        tx_.emplace(store_.begin());
        tx_started_ = now_seconds();
    }
    if (links_.has(prep_.campaign.name, run.key)) {
        ++taken_;
        return;
    }
    if (campaign_id_ == 0) campaign_id_ = store_.add_campaign(info_);
    rec_.scenario = &prep_.scenarios[s];
    rec_.scenario_hash = prep_.scenario_hashes[s];
    rec_.scenario_params = &prep_.scenario_params[s];
    rec_.run_number = run.run_number;
    const PolicyLibrary& lib = *prep_.policies[p].library;
    rec_.policy = lib.name();
    rec_.policy_version = lib.version();
    rec_.policy_sha256 = lib.sha256();
    rec_.policy_path = lib.path();
    rec_.policy_config = prep_.policies[p].config_text;
    rec_.policy_params = &prep_.policy_params[p];
    rec_.result = result;
    rec_.bounds = prep_.bounds[s];
    rec_.wall_time_s = wall_time_s;
    rec_.instance_bound = instance_bound;
    const std::int64_t run_id = store_.add_run(campaign_id_, rec_);
    links_.add(prep_.campaign.name, run.key, run_id, run.index, pt.experiment);
    ++written_;
    if (++pending_ >= commit_runs || now_seconds() - tx_started_ >= commit_seconds) flush();
}

void CampaignWriter::flush() {
    if (tx_) {
        tx_->commit();
        tx_.reset();
    }
    pending_ = 0;
}

void note_missing_policies(const PreparedCampaign& prep) {
    for (const auto& m : prep.missing_policies)
        std::cerr << fmt::format("seqalloc campaign: note: optional policy skipped: {}\n", m);
}

void print_campaign_summary(const PreparedCampaign& prep, const CampaignWriter& writer,
                            const std::string& db, double wall_s, int threads, int ranks,
                            bool json) {
    const Campaign& c = prep.campaign;
    const Shard shard = prep.shard;
    if (json) {
        nlohmann::json j = {{"campaign", c.name},
                            {"runs_total", prep.in_scope.size()},
                            {"runs_done", writer.written()},
                            {"runs_skipped", writer.skipped()},
                            {"runs_taken_by_others", writer.taken_by_others()},
                            {"runs_unavailable", prep.runs_unavailable},
                            {"missing_policies", prep.missing_policies},
                            {"shard", fmt::format("{}/{}", shard.index, shard.count)},
                            {"threads", threads},
                            {"db", db},
                            {"wall_s", wall_s}};
        if (ranks > 1) j["ranks"] = ranks;
        print_json(j);
        return;
    }
    std::cout << fmt::format(
        "campaign {}{}: {} runs in scope (shard {}/{}), {} run now, {} already stored; {:.1f} s, "
        "{:.0f} runs/s, {} thread{}; stored in {}\n",
        c.name, ranks > 1 ? fmt::format(" (MPI, {} ranks)", ranks) : "", prep.in_scope.size(),
        shard.index, shard.count, writer.written(), writer.skipped(), wall_s,
        writer.written() / std::max(wall_s, 1e-9), threads, threads == 1 ? "" : "s", db);
    if (writer.taken_by_others())
        std::cout << fmt::format(
            "  {} runs were stored meanwhile by another process on this database (not stored "
            "again)\n",
            writer.taken_by_others());
    if (prep.runs_unavailable)
        std::cout << fmt::format(
            "  {} runs skipped: optional policies that cannot be created (plugin or model "
            "missing): {}\n",
            prep.runs_unavailable, fmt::join(prep.missing_policies, ", "));
}

void run_local(const PreparedCampaign& prep, CampaignWriter& writer, int threads,
               Progress& progress) {
    const auto& todo = writer.todo();
    if (todo.empty()) return;
    BatchRunner runner(prep.scenarios, prep.policies, threads);
    // Jobs are made in order as workers take them, results come back in that order.
    auto next = todo.begin(), stored = todo.begin();
    runner.run(
        todo.size(), [&](std::size_t) { return prep.job_of(*next++); },
        [&](const JobResult& r) {
            writer.add(*stored++, r.result, r.wall_time_s, r.instance_bound);
        },
        [&](std::size_t done, std::size_t) { progress.update(done); });
}

}  // namespace seqalloc::cli
