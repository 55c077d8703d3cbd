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

inline constexpr int kSchemaVersion = 1;

struct CampaignInfo {
    std::string name;
    std::string kind = "run";  // run | campaign | train
    std::string command_line;
    std::string source_text;  // the campaign or scenario file verbatim
};

struct RunRecord {
    const ScenarioDef* scenario = nullptr;
    std::string scenario_hash;  // ScenarioDef::hash(), computed once per scenario
    // ScenarioDef::params() (the run_param rows), computed once per scenario; when null,
    // add_run computes them itself.
    const std::vector<std::pair<std::string, std::string>>* scenario_params = nullptr;
    std::uint64_t run_number = 0;
    std::string policy, policy_version, policy_sha256, policy_config;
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
    void prepare();
    std::string path_;
    std::unique_ptr<SQLite::Database> db_;
    // ins_param_ (prepared for params_rows_ rows) and ins_comm_ are prepared when first needed.
    std::unique_ptr<SQLite::Statement> ins_run_, ins_param_, ins_bound_, ins_scalar_, ins_comm_;
    std::size_t params_rows_ = 0;
};

// Build provenance recorded with every campaign.
struct BuildInfo {
    static const char* git_commit();
    static bool git_dirty();
    static const char* compiler();
    static const char* build_type();
    static const char* version();
};

}  // namespace seqalloc
