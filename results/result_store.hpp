// results/result_store.hpp — every run and its lower bounds in SQLite (docs/results.md).
//
// The schema follows OMNeT++'s SQLite result files: a campaign row per invocation,
// a run row per Monte Carlo run, and name/value tables for parameters, bounds and
// further scalars. Writes happen inside a transaction the caller opens and commits,
// so an interrupted invocation leaves no half-written run.
//
//   ResultStore db("results/seqalloc.db");
//   auto tx = db.begin();
//   std::int64_t c = db.add_campaign(info);
//   db.add_run(c, record);
//   tx.commit();
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/kernel/simulation.hpp"

namespace SQLite {
class Database;
class Statement;
class Transaction;
}  // namespace SQLite

namespace seqalloc {

class PolicyLibrary;
class PolicyConfig;

// Version 2: typed run_param values, every scenario and communication key of every run, the
// files a policy read (model_sha256, ...) and run.policy_path. Version 1 files are migrated
// when opened for writing, and read (merged, reported) as they are.
inline constexpr int kSchemaVersion = 2;
inline constexpr int kOldestSchemaVersion = 1;

// One run_param row: integer and real keys as numbers, so SQL compares them as numbers.
struct StoredParam {
    std::string name;
    std::variant<std::int64_t, double, std::string> value;
};
using StoredParams = std::vector<StoredParam>;

// Every scenario key (scenario_table()) and every communication key (comm::comm_keys()) of
// `s`, typed by its row, in table order: the run_param rows of each of its runs. The
// communication keys are stored for ideal runs too (ScenarioDef::params(), which the
// identities hash, leaves them out there).
StoredParams stored_params(const ScenarioDef& s);
// The row for parameter `name` stored as `text` by schema version 1 (always text): a number
// when `name` is an integer or real key, else the text.
StoredParam typed_param(const std::string& name, const std::string& text);
// SQL copying the version-1 run_param rows of table `src` into table `dst`, typed, with the
// comm = ideal row version 1 left out. `id_map` ("" or a table (old, new)) renumbers the runs.
// Runs on a ResultStore's connection (it defines the SQL function this uses).
std::string v1_params_copy_sql(const std::string& src, const std::string& dst,
                               const std::string& id_map);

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
    Tx begin();

    std::int64_t add_campaign(const CampaignInfo& info);
    std::int64_t add_run(std::int64_t campaign_id, const RunRecord& rec);

    SQLite::Database& db() noexcept { return *db_; }
    const std::string& path() const noexcept { return path_; }

private:
    void open_schema();
    void prepare();
    void insert_params(std::int64_t run_id, const StoredParams& params);
    std::string path_;
    std::unique_ptr<SQLite::Database> db_;
    // ins_comm_ and the run_param statements (one per row count) are prepared when first needed.
    std::unique_ptr<SQLite::Statement> ins_run_, ins_bound_, ins_scalar_, ins_comm_;
    std::vector<std::unique_ptr<SQLite::Statement>> ins_params_;  // index: rows per statement
};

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
