#include "results/result_store.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>

#include <charconv>
#include <chrono>
#include <ctime>
#include <span>
#include <stdexcept>
#include <type_traits>

#include "core/config/sha256.hpp"
#include "core/runtime/plugin_loader.hpp"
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

// A key's text (Key::get: std::to_string or keys::num, the shortest text that reads back as
// the same double) as the number it is; the text when it is not one.
template <class T>
bool read_number(const std::string& text, T& v) {
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, v);
    return !text.empty() && ec == std::errc() && ptr == end;
}

template <class C>
StoredParam typed(const keys::Key<C>& k, std::string text) {
    StoredParam p{std::string(k.name), std::string()};
    std::int64_t i = 0;
    double d = 0;
    if (k.kind == keys::Kind::integer && read_number(text, i))
        p.value = i;
    else if (k.kind == keys::Kind::real && read_number(text, d))
        p.value = d;
    else
        p.value = std::move(text);
    return p;
}

// seqalloc_typed_param(name, value): typed_param for SQL, to migrate and merge version 1 rows.
void typed_param_sql(sqlite3_context* ctx, int, sqlite3_value** argv) {
    const auto* name = sqlite3_value_text(argv[0]);
    const auto* text = sqlite3_value_text(argv[1]);
    if (!name || !text || sqlite3_value_type(argv[1]) != SQLITE_TEXT) {
        sqlite3_result_value(ctx, argv[1]);
        return;
    }
    const StoredParam p =
        typed_param(reinterpret_cast<const char*>(name), reinterpret_cast<const char*>(text));
    if (const auto* i = std::get_if<std::int64_t>(&p.value))
        sqlite3_result_int64(ctx, *i);
    else if (const auto* d = std::get_if<double>(&p.value))
        sqlite3_result_double(ctx, *d);
    else
        sqlite3_result_value(ctx, argv[1]);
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

StoredParams stored_params(const ScenarioDef& s) {
    StoredParams out;
    for (const auto& k : scenario_table()) out.push_back(typed(k, k.get(s)));
    for (const auto& k : comm::comm_keys()) out.push_back(typed(k, k.get(s.comm)));
    return out;
}

StoredParam typed_param(const std::string& name, const std::string& text) {
    if (const auto* k = keys::find(scenario_table(), name)) return typed(*k, text);
    if (const auto* k = keys::find(comm::comm_keys(), name)) return typed(*k, text);
    return {name, text};
}

StoredParams policy_file_params(const PolicyLibrary& lib, const PolicyConfig& config) {
    StoredParams out;
    for (const auto& [key, file] : lib.file_options(config))
        out.push_back({key + "_sha256", sha256_file_hex(file)});
    return out;
}

std::string v1_params_copy_sql(const std::string& src, const std::string& dst,
                               const std::string& id_map) {
    // Version 1 stored every value as text, and the communication keys only when comm was not
    // ideal: a run without a comm row ran with comm = ideal (one row per run, found through
    // its segments row). Its other communication keys were not stored and had no effect; they
    // stay absent.
    const std::string join = id_map.empty() ? "" : " JOIN " + id_map + " p ON p.old = x.run_id";
    const std::string id = id_map.empty() ? "x.run_id" : "p.new";
    return fmt::format(
        "INSERT INTO {1} (run_id, name, value) SELECT {2}, x.name, "
        "seqalloc_typed_param(x.name, x.value) FROM {0} x{3};"
        "INSERT INTO {1} (run_id, name, value) SELECT {2}, 'comm', 'ideal' FROM {0} x{3} "
        "WHERE x.name = 'segments' AND NOT EXISTS "
        "(SELECT 1 FROM {0} c WHERE c.run_id = x.run_id AND c.name = 'comm');",
        src, dst, id, join);
}

namespace {
// Version 1 -> 2 inside the caller's write transaction: run gains policy_path (last, as in the
// schema), run_param is rebuilt without a declared type and typed, the views are redefined.
void migrate_v1(SQLite::Database& db) {
    db.exec(
        "DROP VIEW IF EXISTS run_vs_bound; DROP VIEW IF EXISTS summary; "
        "DROP VIEW IF EXISTS summary_bounds;"
        "ALTER TABLE run ADD COLUMN policy_path TEXT NOT NULL DEFAULT '';"
        "ALTER TABLE run_param RENAME TO run_param_v1;");
    db.exec(kSchemaSql);  // the new run_param and the views
    db.exec(v1_params_copy_sql("run_param_v1", "run_param", ""));
    db.exec("DROP TABLE run_param_v1");
}
}  // namespace

ResultStore::ResultStore(const std::string& path) : path_(path) {
    try {
        db_ =
            std::make_unique<SQLite::Database>(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        db_->setBusyTimeout(10000);
        db_->createFunction("seqalloc_typed_param", 2, true, nullptr, &typed_param_sql);
        // Identify the file before changing anything in it (WAL mode is written to the file).
        const int version = db_->execAndGet("PRAGMA user_version").getInt();
        const int tables = db_->execAndGet("SELECT count(*) FROM sqlite_master").getInt();
        if (version == 0 && tables != 0 && !db_->tableExists("run"))
            throw std::runtime_error(fmt::format("{}: not a seqalloc results database", path));
        if (version != 0 && (version < kOldestSchemaVersion || version > kSchemaVersion))
            throw std::runtime_error(
                fmt::format("{}: schema version {}, this seqalloc reads versions {} to {}", path,
                            version, kOldestSchemaVersion, kSchemaVersion));
        db_->exec("PRAGMA journal_mode = WAL");
        db_->exec("PRAGMA synchronous = NORMAL");
        db_->exec("PRAGMA foreign_keys = ON");
        if (version != kSchemaVersion) open_schema();
    } catch (const SQLite::Exception& e) {
        throw std::runtime_error(fmt::format("{}: {}", path, e.what()));
    }
    prepare();
}

// Creates the schema in a new file or migrates an older one. The version is read again under
// the write lock: another process may have done it meanwhile (IF NOT EXISTS throughout, so
// two processes creating one file at once agree too).
void ResultStore::open_schema() {
    SQLite::Transaction tx(*db_, SQLite::TransactionBehavior::IMMEDIATE);
    const int version = db_->execAndGet("PRAGMA user_version").getInt();
    if (version == kSchemaVersion) return;
    if (version == 1)
        migrate_v1(*db_);
    else
        db_->exec(kSchemaSql);
    db_->exec(fmt::format("PRAGMA user_version = {}", kSchemaVersion));
    tx.commit();
}

ResultStore::~ResultStore() = default;

void ResultStore::prepare() {
    ins_run_ = std::make_unique<SQLite::Statement>(
        *db_,
        "INSERT INTO run (campaign_id, run_number, seed, scenario, scenario_hash, robots, policy, "
        "policy_version, "
        "policy_sha256, policy_config, status, completion_time, wait_steps, events, decisions, "
        "invalid_actions, "
        "trace_hash, wall_time, policy_path) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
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

void ResultStore::insert_params(std::int64_t run_id, const StoredParams& params) {
    if (ins_params_.size() <= params.size()) ins_params_.resize(params.size() + 1);
    auto& st = ins_params_[params.size()];
    if (!st) st = std::make_unique<SQLite::Statement>(*db_, rows_sql("run_param", params.size()));
    int i = 1;
    for (const auto& p : params) {
        st->bind(i++, run_id);
        st->bindNoCopy(i++, p.name);
        std::visit(
            [&](const auto& v) {
                if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::string>)
                    st->bindNoCopy(i, v);
                else
                    st->bind(i, v);
            },
            p.value);
        ++i;
    }
    st->exec();
    st->reset();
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
    st.bindNoCopy(19, rec.policy_path);
    st.exec();
    st.reset();
    const std::int64_t run_id = db_->getLastInsertRowid();

    // One multi-row INSERT per table and run: a third of the statement executions of
    // row-by-row inserts (the bulk of the storage cost at tens of thousands of runs/s).
    // The parameters are the same for every run of a scenario: the caller types them once.
    StoredParams own_params;
    insert_params(run_id,
                  rec.scenario_params ? *rec.scenario_params : (own_params = stored_params(s)));
    if (rec.policy_params && !rec.policy_params->empty()) insert_params(run_id, *rec.policy_params);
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
