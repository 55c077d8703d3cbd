// results/result_store.hpp — every run and its lower bounds in SQLite (docs/results.md).
//
// The schema follows OMNeT++'s SQLite result files: a campaign row per invocation,
// a run row per Monte Carlo run, and name/value tables for parameters, bounds and
// further scalars (in version 3 views over what is stored once per configuration: a
// parameter set and a setup row, and one run_data row per run). Writes happen inside a
// transaction the caller opens and commits, so an interrupted invocation leaves no
// half-written run.
//
//   ResultStore db("results/seqalloc.db");
//   auto tx = db.begin();
//   std::int64_t c = db.add_campaign(info);
//   db.add_run(c, record);
//   tx.commit();
#pragma once
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/kernel/run_result.hpp"

namespace SQLite {
class Database;
class Statement;
class Transaction;
}  // namespace SQLite

namespace seqalloc {

class PolicyLibrary;
class PolicyConfig;

// Version 3: what the runs of one configuration share is stored once (a parameter set keyed by
// the SHA-256 of its rows; a setup row with the scenario, policy and lower bounds), the scalars
// are columns of run_data, and views named run, run_param, lower_bound and scalar give version
// 2's rows. Version 2 had typed run_param values, every scenario and communication key of
// every run, the files a policy read (model_sha256, ...) and run.policy_path. Versions 1 and 2
// are migrated when opened for writing, and read (merged, reported) as they are.
// Version 4: campaign_run is a view of campaign_run_data (campaign and experiment names as ids,
// the run key as its 32 bytes), with version 3's rows; version 3 is migrated on write open too.
// Version 5: the robot-failure scalars (failures, repairs, tasks_lost, tasks_released,
// work_lost_steps, splits, split_steps, split_max_steps) are run_data columns, NULL for runs
// without failures; the failure bound is lower_bound `failure` (a lower_bound_extra row) when
// finite; status `failed`. Versions 3 and 4 are migrated by adding the columns (NULL).
inline constexpr int kSchemaVersion = 5;
inline constexpr int kOldestSchemaVersion = 1;

// One run_param row: integer and real keys as numbers, so SQL compares them as numbers.
struct StoredParam {
    std::string name;
    std::variant<std::int64_t, double, std::string> value;
    bool operator==(const StoredParam&) const = default;
};
using StoredParams = std::vector<StoredParam>;

// Every scenario key (scenario_table()) and every communication key (comm::comm_keys()) of
// `s`, typed by its row, in table order, then `streams` (kStreamLayout, core/base/streams.hpp):
// the run_param rows of each of its runs. The communication keys are stored for ideal runs
// too (ScenarioDef::params(), which the identities hash, leaves them out there). A run
// without a `streams` row was stored with layout 1.
StoredParams stored_params(const ScenarioDef& s);
// The row for parameter `name` stored as `text` by schema version 1 (always text): a number
// when `name` is an integer or real key, else the text.
StoredParam typed_param(const std::string& name, const std::string& text);
// SQL copying the version-1 run_param rows of table `src` into table `dst`, typed, with the
// comm = ideal row version 1 left out. `id_map` ("" or a table (old, new)) renumbers the runs.
// Runs on a ResultStore's connection (it defines the SQL function this uses).
std::string v1_params_copy_sql(const std::string& src, const std::string& dst,
                               const std::string& id_map);

// param_set.hash of a run's run_param rows: SHA-256 of their canonical text (each row's name,
// type and value, in name order), so the same rows give the same hash in any order.
std::string param_set_hash(StoredParams params);

// The version-2 shaped relations (tables or views) of a database, to copy runs out of.
struct RunSource {
    std::string run, run_param, lower_bound, scalar;  // e.g. "src.run"
    int version = kSchemaVersion;                     // 1: text run_param values, no policy_path
};
// Copies the runs of `src` listed in table `pick` (old INTEGER PRIMARY KEY, new) into this
// schema's tables of `main` as run `new`, sharing (or adding) parameter sets and setups.
// `campaign_map` is "" (campaign ids kept) or a table (old, new). Runs on a ResultStore's
// connection (it defines the SQL functions this uses), inside the caller's transaction.
void copy_runs(SQLite::Database& db, const RunSource& src, const std::string& pick,
               const std::string& campaign_map);

struct CampaignInfo {
    std::string name;
    std::string kind = "run";  // run | campaign | train
    std::string command_line;
    std::string source_text;  // the campaign or scenario file verbatim
};

struct RunRecord {
    const ScenarioDef* scenario = nullptr;
    std::string scenario_hash;  // ScenarioDef::hash(), computed once per scenario
    // stored_params(*scenario), computed once per scenario; when null, add_run computes them.
    const StoredParams* scenario_params = nullptr;
    // Further run_param rows of the policy (policy_file_params), e.g. model_sha256; may be null.
    const StoredParams* policy_params = nullptr;
    std::uint64_t run_number = 0;
    std::string policy, policy_version, policy_sha256, policy_config, policy_path;
    RunResult result;
    LowerBounds bounds;
    // lower_bound `instance` of this run (instance_bound(), from its realised loads); NaN: not
    // stored (runs with robot failures, whose schedules the bound does not cover).
    double instance_bound = std::numeric_limits<double>::quiet_NaN();
    // Further lower_bound_extra and scalar_extra rows of this run (e.g. `optimum`, `proven`).
    std::vector<std::pair<std::string, double>> extra_bounds, extra_scalars;
    double wall_time_s = 0;
};

class ResultStore {
public:
    // Opens (creating when missing) the database and its schema; throws std::runtime_error
    // when the file is not a seqalloc database of a version this build understands.
    explicit ResultStore(const std::string& path);
    ~ResultStore();
    ResultStore(const ResultStore&) = delete;
    ResultStore& operator=(const ResultStore&) = delete;

    class Tx {
    public:
        explicit Tx(SQLite::Database& db);
        ~Tx();  // rolls back unless committed
        Tx(Tx&&) noexcept;
        void commit();

    private:
        std::unique_ptr<SQLite::Transaction> tx_;
    };
    Tx begin();  // forgets the setup remembered by add_run (a rollback may have removed it)

    std::int64_t add_campaign(const CampaignInfo& info);
    std::int64_t add_run(std::int64_t campaign_id, const RunRecord& rec);
    // How many copies of run rec.run_number of rec's configuration are stored (run_identity).
    std::int64_t stored_copies(const RunRecord& rec);

    SQLite::Database& db() noexcept { return *db_; }
    const std::string& path() const noexcept { return path_; }

private:
    // What makes a run's setup row: the last one is remembered with its id.
    struct SetupKey {
        std::string scenario_hash, scenario, policy, policy_version, policy_sha256, policy_config,
            policy_path;
        std::int64_t seed = 0, robots = 0;
        double bounds[3] = {0, 0, 0};
        StoredParams params;  // the scenario's rows, then the policy's
    };
    void open_schema();
    void prepare();
    std::int64_t setup_id(const RunRecord& rec);
    std::int64_t param_set_id(const StoredParams& params);
    std::string path_;
    std::unique_ptr<SQLite::Database> db_;
    std::unique_ptr<SQLite::Statement> ins_run_, find_set_, ins_set_, find_setup_, ins_setup_,
        ins_bound_, ins_scalar_, find_copies_;
    SetupKey last_key_;
    std::int64_t last_setup_ = 0;  // 0: none remembered
};

// A run's identity for `seqalloc run` and `seqalloc optimum` (docs/results.md): the configuration
// the summary view groups by (scenario hash and name, policy, its options as written, robots),
// the seed (not in the scenario hash) and the run number, as a campaign's run key is its
// scenario parameters, policy, options and run number. The SQL condition over the relation
// `run` of any schema version, with the parameters scenario_hash, scenario, policy,
// policy_config, robots, seed (1 to 6) in that order.
inline constexpr const char* kRunIdentitySql =
    "scenario_hash = ?1 AND scenario = ?2 AND policy = ?3 AND policy_config = ?4 AND robots = ?5 "
    "AND seed = ?6";
// The run numbers in [first, last] of rec's configuration that `db` holds, sorted, each once.
std::vector<std::uint64_t> stored_run_numbers(SQLite::Database& db, const RunRecord& rec,
                                              std::uint64_t first, std::uint64_t last);

// The run_param rows naming the files a policy reads (options declared as paths, its own or
// its base policy's): "<option>_sha256" = the file's SHA-256 (model_sha256 for --model).
// Computed once per policy configuration; throws std::runtime_error when a file is unreadable.
StoredParams policy_file_params(const PolicyLibrary& lib, const PolicyConfig& config);

// Build provenance recorded with every campaign.
struct BuildInfo {
    static const char* git_commit();
    static bool git_dirty();
    static const char* compiler();
    static const char* build_type();
    static const char* version();
};

}  // namespace seqalloc
