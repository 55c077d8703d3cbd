#include "results/run_batch.hpp"

#include <SQLiteCpp/SQLiteCpp.h>
#include <fmt/format.h>

#include <chrono>
#include <filesystem>

#include "core/base/key_table.hpp"
#include "core/campaign/campaign.hpp"
#include "core/config/ini.hpp"
#include "core/config/scenario_io.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "results/db_files.hpp"

namespace seqalloc {

namespace {

// What every stored run of the batch shares: scenario, parameters, policy, bounds.
RunRecord run_record(const ScenarioDef& def, const PolicySpec& policy,
                     const StoredParams& scenario_params, const StoredParams& policy_params) {
    RunRecord rec;
    rec.scenario = &def;
    rec.scenario_hash = def.hash();
    rec.scenario_params = &scenario_params;
    rec.policy_params = &policy_params;
    rec.policy = policy.library->name();
    rec.policy_version = policy.library->version();
    rec.policy_sha256 = policy.library->sha256();
    rec.policy_path = policy.library->path();
    rec.policy_config = policy.config_text;
    rec.bounds = lower_bounds(def.info(), def.failure_plan());
    return rec;
}

// The scenario file's text ("" when it cannot be read now: it was read when it was parsed).
std::string file_text(const std::string& path) {
    try {
        return read_input_file(path, path);
    } catch (const InputError&) {
        return "";
    }
}

// The campaign row of the batch's runs; the database is checked here, read only (the writer
// opens the file at the first finished run).
CampaignInfo campaign_info(const BatchStore& store, const ScenarioDef& def, const RunRecord& rec,
                           std::size_t runs) {
    CampaignInfo info;
    info.name = fmt::format("run {} {} x{}", def.name, rec.policy, runs);
    if (store.campaign_name) {
        info.name = *store.campaign_name;
        if (info.name.empty()) throw InputError("--campaign-name: must not be empty");
    }
    info.kind = "run";
    info.command_line = store.command_line;
    if (!store.scenario_file.empty()) info.source_text = file_text(store.scenario_file);
    check_store_target(store.db);
    return info;
}

// The run numbers first..first+runs-1 that the database holds for rec's configuration already
// (none with `again`, or when the file is new): they are not run again.
std::vector<std::uint64_t> runs_stored_already(const BatchStore& store, const RunRecord& rec,
                                               std::uint64_t first, std::size_t runs) {
    if (store.again) return {};
    std::error_code ec;
    if (!std::filesystem::exists(store.db, ec) || std::filesystem::file_size(store.db, ec) == 0)
        return {};
    const auto db = open_read_only(store.db);
    if (db->execAndGet("SELECT count(*) FROM sqlite_master WHERE name = 'run'").getInt() == 0)
        return {};
    return stored_run_numbers(*db, rec, first, first + runs - 1);
}

}  // namespace

LoadedPolicy load_policy(std::unique_ptr<PolicyLibrary> library, PolicyConfig config,
                         const ScenarioDef& def) {
    LoadedPolicy out;
    out.library = std::move(library);
    out.spec.config = std::move(config);
    out.spec.config_text = join_options(out.spec.config.values);
    out.spec.library = out.library.get();
    probe_policy(out.spec, def);  // fail now (options, model, a base's model), not in a worker
    return out;
}

void FailureTally::add(const FailureStats& f) {
    failures.add(static_cast<double>(f.failures));
    repairs.add(static_cast<double>(f.repairs));
    tasks_lost.add(f.tasks_lost);
    tasks_released.add(static_cast<double>(f.tasks_released));
    work_lost.add(f.work_lost_steps);
    splits.add(static_cast<double>(f.splits));
    split_steps.add(f.split_steps);
    split_max = std::max(split_max, f.split_max_steps);
}

void BatchTally::add(const JobResult& r) {
    ++by_status[static_cast<std::size_t>(r.result.status)];
    if (r.result.status == RunStatus::ok) {
        completion.add(r.result.completion_steps);
        wait.add(r.result.wait_steps);
        const double bound = r.instance_bound;
        if (std::isfinite(bound) && bound > 0) {
            instance.add(bound);
            ratio.add(r.result.completion_steps / bound);
            if (r.result.completion_steps <= bound + 1e-9) ++at_instance;
        }
    }
    if (failures_on) failure.add(r.result.failure);
}

std::string BatchTally::not_ok_text() const {
    std::string text =
        fmt::format("{} timed out (the time cap), {} stalled (no event could change the state)",
                    by_status[1], by_status[2]);
    if (failures_on || by_status[3] > 0)
        text += fmt::format(", {} failed (a task lost or every robot failed)", by_status[3]);
    return text;
}

BatchRange parse_batch_range(const std::string& runs, const std::string& first_run,
                             const std::string& threads, long long max_runs) {
    BatchRange r;
    r.runs = static_cast<std::size_t>(parse_integer("runs", runs, 1, max_runs));
    r.first = static_cast<std::uint64_t>(parse_integer("first-run", first_run, 0, (1LL << 62)));
    if (r.first + r.runs - 1 > (std::uint64_t{1} << 62))
        throw InputError(fmt::format("runs: first-run + runs - 1 = {}: must be at most {}",
                                     r.first + r.runs - 1, std::uint64_t{1} << 62));
    r.threads = static_cast<int>(parse_integer("threads", threads, 1, 256));
    return r;
}

RunBatch::RunBatch(const ScenarioDef& def, const PolicySpec& policy, BatchRange range,
                   std::optional<BatchStore> store)
    : def_(def),
      policy_(policy),
      range_(range),
      scenario_params_(stored_params(def)),
      policy_params_(policy_file_params(*policy.library, policy.config)),
      rec_(run_record(def, policy, scenario_params_, policy_params_)),
      tally_(def.failure.on()) {
    if (!store) return;
    writer_.emplace(store->db, campaign_info(*store, def, rec_, range_.runs), store->again);
    stored_ = runs_stored_already(*store, rec_, range_.first, range_.runs);
}

double RunBatch::run(const std::function<void(std::size_t)>& progress) {
    BatchRunner runner({def_}, {policy_}, range_.threads);
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t n = todo();
    // Jobs are made as workers take them: memory does not grow with the number of runs.
    runner.run(
        n,
        [this](std::size_t i) {
            return Job{0, 0, missing_run(range_.first, stored_, i)};
        },
        [this](const JobResult& r) {
            tally_.add(r);
            if (!writer_) return;
            rec_.run_number = r.job.run_number;
            rec_.result = r.result;
            rec_.wall_time_s = r.wall_time_s;
            rec_.instance_bound = r.instance_bound;
            writer_->add(rec_);
        },
        [&progress](std::size_t done, std::size_t) {
            if (progress) progress(done);
        });
    if (writer_) writer_->flush();
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return n / std::max(took, 1e-9);
}

// stored[j] - first - j, non-decreasing, is how many are missing before stored[j].
std::uint64_t missing_run(std::uint64_t first, const std::vector<std::uint64_t>& stored,
                          std::size_t i) {
    std::size_t lo = 0, hi = stored.size();
    while (lo < hi) {
        const std::size_t mid = (lo + hi) / 2;
        if (stored[mid] - first - mid <= i)
            lo = mid + 1;
        else
            hi = mid;
    }
    return first + i + lo;
}

}  // namespace seqalloc
