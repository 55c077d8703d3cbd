#include "results/result_store.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <chrono>
#include <ctime>
#include <span>
#include <stdexcept>

#include "results/build_info.hpp"
#include "results/schema_sql.hpp"

namespace seqalloc {

const char* BuildInfo::git_commit() {
    return SEQALLOC_GIT_COMMIT;
}
bool BuildInfo::git_dirty() {
    return SEQALLOC_GIT_DIRTY != 0;
}
const char* BuildInfo::compiler() {
    return SEQALLOC_COMPILER;
}
const char* BuildInfo::build_type() {
    return SEQALLOC_BUILD_TYPE;
}
const char* BuildInfo::version() {
    return SEQALLOC_VERSION;
}

namespace {
constexpr std::size_t kFixedScalars = 6;
constexpr std::size_t kCommScalars = 12;  // stored only when comm != ideal

// Binds (run_id, name, value) for every row, in order, to a multi-row INSERT and runs it.
void insert_rows(SQLite::Statement& st, std::int64_t run_id,
                 std::span<const std::pair<const char*, double>> rows) {
    int i = 1;
    for (const auto& [k, v] : rows) {
        st.bind(i++, run_id);
        st.bindNoCopy(i++, k);
        st.bind(i++, v);
    }
    st.exec();
    st.reset();
}

std::string rows_sql(const char* table, std::size_t n) {
    std::string sql = fmt::format("INSERT INTO {} (run_id, name, value) VALUES ", table);
    for (std::size_t i = 0; i < n; ++i) sql += i ? ",(?,?,?)" : "(?,?,?)";
    return sql;
}

std::string utc_now() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}
}  // namespace

ResultStore::ResultStore(const std::string& path) : path_(path) {
    try {
        db_ =
            std::make_unique<SQLite::Database>(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        db_->setBusyTimeout(10000);
        // Identify the file before changing anything in it (WAL mode is written to the file).
        const int version = db_->execAndGet("PRAGMA user_version").getInt();
        const int tables = db_->execAndGet("SELECT count(*) FROM sqlite_master").getInt();
        if (version == 0 && tables != 0 && !db_->tableExists("run"))
            throw std::runtime_error(fmt::format("{}: not a seqalloc results database", path));
        if (version != 0 && version != kSchemaVersion)
            throw std::runtime_error(
                fmt::format("{}: schema version {}, this seqalloc writes version {}", path, version,
                            kSchemaVersion));
        db_->exec("PRAGMA journal_mode = WAL");
        db_->exec("PRAGMA synchronous = NORMAL");
        db_->exec("PRAGMA foreign_keys = ON");
        if (version == 0) {  // IF NOT EXISTS throughout: two processes creating it at once agree
            SQLite::Transaction tx(*db_, SQLite::TransactionBehavior::IMMEDIATE);
            db_->exec(kSchemaSql);
            db_->exec(fmt::format("PRAGMA user_version = {}", kSchemaVersion));
            tx.commit();
        }
    } catch (const SQLite::Exception& e) {
        throw std::runtime_error(fmt::format("{}: {}", path, e.what()));
    }
    prepare();
}

ResultStore::~ResultStore() = default;

void ResultStore::prepare() {
    ins_run_ = std::make_unique<SQLite::Statement>(
        *db_,
        "INSERT INTO run (campaign_id, run_number, seed, scenario, scenario_hash, robots, policy, "
        "policy_version, "
        "policy_sha256, policy_config, status, completion_time, wait_steps, events, decisions, "
        "invalid_actions, "
        "trace_hash, wall_time) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    ins_bound_ = std::make_unique<SQLite::Statement>(*db_, rows_sql("lower_bound", 3));
    ins_scalar_ = std::make_unique<SQLite::Statement>(*db_, rows_sql("scalar", kFixedScalars));
}

// IMMEDIATE: the write lock is taken at BEGIN, so what a writer reads inside its transaction
// (which campaign runs are stored) cannot be changed by another process before it commits.
ResultStore::Tx::Tx(SQLite::Database& db)
    : tx_(std::make_unique<SQLite::Transaction>(db, SQLite::TransactionBehavior::IMMEDIATE)) {}
ResultStore::Tx::~Tx() = default;
ResultStore::Tx::Tx(Tx&&) noexcept = default;
void ResultStore::Tx::commit() {
    tx_->commit();
}

ResultStore::Tx ResultStore::begin() {
    return Tx(*db_);
}

std::int64_t ResultStore::add_campaign(const CampaignInfo& info) {
    SQLite::Statement st(
        *db_,
        "INSERT INTO campaign (name, kind, created_at, git_commit, git_dirty, compiler, "
        "build_type, "
        "seqalloc_version, command_line, source_text) VALUES (?,?,?,?,?,?,?,?,?,?)");
    st.bind(1, info.name);
    st.bind(2, info.kind);
    st.bind(3, utc_now());
    st.bind(4, BuildInfo::git_commit());
    st.bind(5, BuildInfo::git_dirty() ? 1 : 0);
    st.bind(6, BuildInfo::compiler());
    st.bind(7, BuildInfo::build_type());
    st.bind(8, BuildInfo::version());
    st.bind(9, info.command_line);
    st.bind(10, info.source_text);
    st.exec();
    return db_->getLastInsertRowid();
}

std::int64_t ResultStore::add_run(std::int64_t campaign_id, const RunRecord& rec) {
    const ScenarioDef& s = *rec.scenario;
    const RunResult& r = rec.result;
    auto& st = *ins_run_;
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    st.bind(2, static_cast<std::int64_t>(rec.run_number));
    st.bind(3, static_cast<std::int64_t>(s.seed));
    st.bindNoCopy(4, s.name);
    st.bindNoCopy(5, rec.scenario_hash);
    st.bind(6, s.model.robots);
    st.bindNoCopy(7, rec.policy);
    st.bindNoCopy(8, rec.policy_version);
    st.bindNoCopy(9, rec.policy_sha256);
    st.bindNoCopy(10, rec.policy_config);
    st.bind(11, to_string(r.status));
    st.bind(12, r.completion_steps);
    st.bind(13, r.wait_steps);
    st.bind(14, static_cast<std::int64_t>(r.events));
    st.bind(15, static_cast<std::int64_t>(r.decisions));
    st.bind(16, static_cast<std::int64_t>(r.invalid_actions));
    char hash[17];
    fmt::format_to_n(hash, sizeof hash, "{:016x}", r.trace_hash);
    hash[16] = '\0';
    st.bind(17, hash);
    st.bind(18, rec.wall_time_s);
    st.exec();
    st.reset();
    const std::int64_t run_id = db_->getLastInsertRowid();

    // One multi-row INSERT per table and run: a third of the statement executions of
    // row-by-row inserts (the bulk of the storage cost at tens of thousands of runs/s).
    // The parameters are the same for every run of a scenario: the caller formats them once.
    std::vector<std::pair<std::string, std::string>> own_params;
    const auto& params = rec.scenario_params ? *rec.scenario_params : (own_params = s.params());
    if (!ins_param_ || params_rows_ != params.size()) {  // comm keys add rows when comm != ideal
        params_rows_ = params.size();
        ins_param_ = std::make_unique<SQLite::Statement>(*db_, rows_sql("run_param", params_rows_));
    }
    int i = 1;
    for (const auto& [k, v] : params) {
        ins_param_->bind(i++, run_id);
        ins_param_->bindNoCopy(i++, k);
        ins_param_->bindNoCopy(i++, v);
    }
    ins_param_->exec();
    ins_param_->reset();
    const std::pair<const char*, double> bounds[3] = {
        {"ideal", rec.bounds.ideal}, {"greedy", rec.bounds.greedy}, {"dqn", rec.bounds.dqn}};
    insert_rows(*ins_bound_, run_id, bounds);
    const std::pair<const char*, double> scalars[kFixedScalars] = {
        {"hold_steps", r.hold_steps},
        {"rounds", static_cast<double>(r.rounds)},
        {"total_load", static_cast<double>(r.total_load)},
        {"rejected_out_of_range", static_cast<double>(r.rejections[1])},
        {"rejected_task_not_free", static_cast<double>(r.rejections[2] + r.rejections[3])},
        {"rejected_abandons_task", static_cast<double>(r.rejections[4])},
    };
    insert_rows(*ins_scalar_, run_id, scalars);
    if (s.comm.mode != comm::CommMode::ideal) {
        const CommStats& c = r.comm;
        const std::pair<const char*, double> comm_scalars[kCommScalars] = {
            {"comm_rounds", double(c.rounds)},
            {"messages_sent", double(c.messages)},
            {"messages_delivered", double(c.messages_delivered)},
            {"messages_lost", double(c.messages_lost)},
            {"transmissions", double(c.transmissions)},
            {"collisions", double(c.collisions)},
            {"bytes", double(c.bytes)},
            {"round_latency_mean", c.latency_mean_steps},
            {"round_latency_p95", c.latency_p95_steps},
            {"protocol_wait_steps", c.protocol_wait_steps},
            {"stale_decisions", double(c.stale_decisions)},
            {"estimated_actions", double(c.estimated_actions)},
        };
        if (!ins_comm_)
            ins_comm_ = std::make_unique<SQLite::Statement>(*db_, rows_sql("scalar", kCommScalars));
        insert_rows(*ins_comm_, run_id, comm_scalars);
    }
    return run_id;
}

}  // namespace seqalloc
