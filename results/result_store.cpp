#include "results/result_store.hpp"

#include <fmt/format.h>
#include <thread>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iterator>
#include <set>
#include <stdexcept>
#include <thread>
#include <type_traits>

#include "core/base/streams.hpp"
#include "core/config/sha256.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "results/build_info.hpp"
#include "results/campaign_store.hpp"
#include "results/db_files.hpp"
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
// The scalars, as run_data columns in schema order: the first kFixedScalars for every run, the
// next ones up to kCommScalarsEnd only when comm != ideal, the robot-failure ones after them
// (schema version 5) only when the scenario has failures on (NULL otherwise).
constexpr std::size_t kFixedScalars = 6;
constexpr std::size_t kCommScalarsEnd = 18;
constexpr const char* kScalarNames[] = {"hold_steps",
                                        "rounds",
                                        "total_load",
                                        "rejected_out_of_range",
                                        "rejected_task_not_free",
                                        "rejected_abandons_task",
                                        "comm_rounds",
                                        "messages_sent",
                                        "messages_delivered",
                                        "messages_lost",
                                        "transmissions",
                                        "collisions",
                                        "bytes",
                                        "round_latency_mean",
                                        "round_latency_p95",
                                        "protocol_wait_steps",
                                        "stale_decisions",
                                        "estimated_actions",
                                        "robot_failures",
                                        "repairs",
                                        "tasks_lost",
                                        "tasks_released",
                                        "work_lost_steps",
                                        "splits",
                                        "split_steps",
                                        "split_max_steps"};
constexpr std::size_t kScalars = std::size(kScalarNames);
static_assert(kScalars == kCommScalarsEnd + 8);
// The failure bound's name in lower_bound (a lower_bound_extra row of each run that has one).
constexpr const char* kFailureBound = "failure";
constexpr const char* kInstanceBound = "instance";
constexpr const char* kBoundNames[] = {"ideal", "greedy", "dqn"};

// run_data's columns but run_id, in schema order.
std::string run_data_columns() {
    std::string out =
        "campaign_id, setup_id, run_number, status, completion_time, wait_steps, events, "
        "decisions, invalid_actions, trace_hash, wall_time";
    for (const char* c : kScalarNames) out += fmt::format(", {}", c);
    return out;
}

// The setup columns but setup_id, in schema order, each prefixed.
std::string setup_columns(const char* prefix) {
    std::string out;
    for (const char* c : {"scenario_hash", "scenario", "seed", "robots", "policy", "policy_version",
                          "policy_sha256", "policy_config", "policy_path", "param_set_id",
                          "bound_ideal", "bound_greedy", "bound_dqn"})
        out += fmt::format("{}{}{}", out.empty() ? "" : ", ", prefix, c);
    return out;
}

// "s.c IS k.c AND ..." over every setup column: the setup row of a key (NULL bounds match).
std::string setup_match(const char* s, const char* k) {
    std::string out;
    for (const char* c : {"scenario_hash", "scenario", "seed", "robots", "policy", "policy_version",
                          "policy_sha256", "policy_config", "policy_path", "param_set_id",
                          "bound_ideal", "bound_greedy", "bound_dqn"})
        out += fmt::format("{}{}.{} IS {}.{}", out.empty() ? "" : " AND ", s, c, k, c);
    return out;
}

// One row's canonical text in param_set_hash: lengths first, so no two row lists share a text.
void append_row_text(std::string& out, const StoredParam& p) {
    out += fmt::format("{}:{}", p.name.size(), p.name);
    if (const auto* i = std::get_if<std::int64_t>(&p.value))
        out += fmt::format("i{};", *i);
    else if (const auto* d = std::get_if<double>(&p.value))
        out += fmt::format("r{};", *d);  // the shortest text that reads back as the same double
    else {
        const auto& t = std::get<std::string>(p.value);
        out += fmt::format("t{}:{};", t.size(), t);
    }
}

// seqalloc_param_hash(name, value): the aggregate param_set_hash of a run's rows, in SQL.
void param_hash_step(sqlite3_context* ctx, int, sqlite3_value** argv) {
    auto** rows = static_cast<StoredParams**>(sqlite3_aggregate_context(ctx, sizeof(void*)));
    if (!rows) {
        sqlite3_result_error_nomem(ctx);
        return;
    }
    try {
        if (!*rows) *rows = new StoredParams;
        StoredParam p;
        const auto* name = sqlite3_value_text(argv[0]);
        p.name = name ? reinterpret_cast<const char*>(name) : "";
        if (sqlite3_value_type(argv[1]) == SQLITE_INTEGER)
            p.value = static_cast<std::int64_t>(sqlite3_value_int64(argv[1]));
        else if (sqlite3_value_type(argv[1]) == SQLITE_FLOAT)
            p.value = sqlite3_value_double(argv[1]);
        else {
            const auto* text = static_cast<const char*>(sqlite3_value_blob(argv[1]));
            p.value = std::string(text ? text : "",
                                  static_cast<std::size_t>(sqlite3_value_bytes(argv[1])));
        }
        (*rows)->push_back(std::move(p));
    } catch (...) {
        sqlite3_result_error_nomem(ctx);
    }
}

void param_hash_final(sqlite3_context* ctx) {
    auto** rows = static_cast<StoredParams**>(sqlite3_aggregate_context(ctx, 0));
    const std::unique_ptr<StoredParams> owned(rows ? *rows : nullptr);
    try {
        const std::string h = param_set_hash(owned ? std::move(*owned) : StoredParams{});
        sqlite3_result_text(ctx, h.c_str(), static_cast<int>(h.size()), SQLITE_TRANSIENT);
    } catch (...) {
        sqlite3_result_error_nomem(ctx);
    }
}

std::string rows_sql(const char* table, const char* id, std::size_t n) {
    std::string sql = fmt::format("INSERT INTO {} ({}, name, value) VALUES ", table, id);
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
    out.push_back({"streams", std::int64_t{kStreamLayout}});  // absent: layout 1
    return out;
}

StoredParam typed_param(const std::string& name, const std::string& text) {
    if (const auto* k = keys::find(scenario_table(), name)) return typed(*k, text);
    if (const auto* k = keys::find(comm::comm_keys(), name)) return typed(*k, text);
    std::int64_t layout = 0;
    if (name == "streams" && std::from_chars(text.data(), text.data() + text.size(), layout).ptr ==
                                 text.data() + text.size())
        return {name, layout};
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

std::string param_set_hash(StoredParams params) {
    std::sort(params.begin(), params.end(),
              [](const StoredParam& a, const StoredParam& b) { return a.name < b.name; });
    std::string text;
    for (const auto& p : params) append_row_text(text, p);
    return sha256_hex(text);
}

namespace {
// Step 1 of copy_runs: each picked run's parameter rows (typed) in temp.cp_param and the hash
// of its set in temp.cp_set; the sets main lacks are added with their rows.
void copy_param_sets(SQLite::Database& db, const RunSource& src, const std::string& pick) {
    if (src.version >= 2)
        db.exec(fmt::format(
            "INSERT INTO temp.cp_param (run_id, name, value) SELECT p.new, x.name, x.value "
            "FROM {} x JOIN {} p ON p.old = x.run_id",
            src.run_param, pick));
    else
        db.exec(v1_params_copy_sql(src.run_param, "temp.cp_param", pick));
    db.exec(fmt::format(
        "INSERT INTO temp.cp_set (run_id, hash) SELECT p.new, (SELECT seqalloc_param_hash(x.name, "
        "x.value) FROM temp.cp_param x WHERE x.run_id = p.new) FROM {} p;"
        "INSERT OR IGNORE INTO main.param_set (hash) SELECT hash FROM temp.cp_set ORDER BY run_id;"
        "INSERT INTO temp.cp_newset (param_set_id, run_id) SELECT s.param_set_id, h.rid FROM "
        "(SELECT hash, MIN(run_id) AS rid FROM temp.cp_set GROUP BY hash) h JOIN main.param_set s "
        "ON s.hash = h.hash WHERE NOT EXISTS (SELECT 1 FROM main.param_set_row q WHERE "
        "q.param_set_id = s.param_set_id);"
        "INSERT INTO main.param_set_row (param_set_id, name, value) SELECT n.param_set_id, x.name, "
        "x.value FROM temp.cp_newset n JOIN temp.cp_param x ON x.run_id = n.run_id;",
        pick));
}

// Step 2: the bounds and scalars of each picked run as columns (temp.cp_bound, temp.cp_scalar);
// names without a column wait in temp.cp_extra for lower_bound_extra and scalar_extra.
void copy_pivots(SQLite::Database& db, const RunSource& src, const std::string& pick) {
    std::string bounds, bound_names, scalars, scalar_names;
    for (const char* b : kBoundNames) {
        bounds += fmt::format(", MAX(CASE WHEN x.name = '{0}' THEN x.value END)", b);
        bound_names += fmt::format("{}'{}'", bound_names.empty() ? "" : ", ", b);
    }
    for (const char* c : kScalarNames) {
        scalars += fmt::format(", MAX(CASE WHEN x.name = '{0}' THEN x.value END)", c);
        scalar_names += fmt::format("{}'{}'", scalar_names.empty() ? "" : ", ", c);
    }
    db.exec(fmt::format(
        "INSERT INTO temp.cp_bound SELECT p.new{2} FROM {0} x JOIN {1} p ON p.old = x.run_id "
        "GROUP BY p.new;",
        src.lower_bound, pick, bounds));
    db.exec(fmt::format(
        "INSERT INTO temp.cp_scalar SELECT p.new{2} FROM {0} x JOIN {1} p ON p.old = x.run_id "
        "GROUP BY p.new;",
        src.scalar, pick, scalars));
    // After the run_data rows (copy_extras): lower_bound_extra and scalar_extra reference them.
    db.exec(fmt::format(
        "INSERT INTO temp.cp_extra (kind, run_id, name, value) SELECT 'bound', p.new, x.name, "
        "x.value FROM {0} x JOIN {2} p ON p.old = x.run_id WHERE x.name NOT IN ({3});"
        "INSERT INTO temp.cp_extra (kind, run_id, name, value) SELECT 'scalar', p.new, x.name, "
        "x.value FROM {1} x JOIN {2} p ON p.old = x.run_id WHERE x.name NOT IN ({4});",
        src.lower_bound, src.scalar, pick, bound_names, scalar_names));
}

// Step 5, once the runs are in run_data: the bounds and scalars of other names.
void copy_extras(SQLite::Database& db) {
    db.exec(
        "INSERT INTO main.lower_bound_extra (run_id, name, value) SELECT run_id, name, value "
        "FROM temp.cp_extra WHERE kind = 'bound' ORDER BY run_id, name;"
        "INSERT INTO main.scalar_extra (run_id, name, value) SELECT run_id, name, value FROM "
        "temp.cp_extra WHERE kind = 'scalar' ORDER BY run_id, name;");
}

// Step 3: each picked run's setup (added to main when missing) in temp.cp_setup.
void copy_setups(SQLite::Database& db, const RunSource& src, const std::string& pick) {
    db.exec(fmt::format(
        "INSERT INTO temp.cp_key SELECT p.new, r.scenario_hash, r.scenario, r.seed, r.robots, "
        "r.policy, r.policy_version, r.policy_sha256, r.policy_config, {2}, s.param_set_id, "
        "b.ideal, b.greedy, b.dqn FROM {0} r JOIN {1} p ON p.old = r.run_id JOIN temp.cp_set h "
        "ON h.run_id = p.new JOIN main.param_set s ON s.hash = h.hash LEFT JOIN temp.cp_bound b "
        "ON b.run_id = p.new;",
        src.run, pick, src.version >= 2 ? "r.policy_path" : "''"));
    db.exec(fmt::format(
        "INSERT INTO main.setup ({0}) SELECT {1} FROM temp.cp_key k WHERE NOT EXISTS "
        "(SELECT 1 FROM main.setup s WHERE {2}) GROUP BY {1} ORDER BY MIN(k.run_id);"
        "INSERT INTO temp.cp_setup SELECT k.run_id, (SELECT MIN(s.setup_id) FROM main.setup s "
        "WHERE {2}) FROM temp.cp_key k;",
        setup_columns(""), setup_columns("k."), setup_match("s", "k")));
}

constexpr const char* kCopyTables[] = {"cp_param",  "cp_set",   "cp_newset", "cp_bound",
                                       "cp_scalar", "cp_extra", "cp_key",    "cp_setup"};

void create_copy_tables(SQLite::Database& db) {
    std::string scalar_cols;
    for (const char* c : kScalarNames) scalar_cols += fmt::format(", {} REAL", c);
    for (const char* t : kCopyTables) db.exec(fmt::format("DROP TABLE IF EXISTS temp.{}", t));
    db.exec(fmt::format(
        "CREATE TEMP TABLE cp_param (run_id INTEGER NOT NULL, name TEXT NOT NULL, value, "
        "PRIMARY KEY (run_id, name)) WITHOUT ROWID;"
        "CREATE TEMP TABLE cp_set (run_id INTEGER PRIMARY KEY, hash TEXT NOT NULL);"
        "CREATE TEMP TABLE cp_newset (param_set_id INTEGER PRIMARY KEY, run_id INTEGER);"
        "CREATE TEMP TABLE cp_bound (run_id INTEGER PRIMARY KEY, ideal REAL, greedy REAL, "
        "dqn REAL);"
        "CREATE TEMP TABLE cp_scalar (run_id INTEGER PRIMARY KEY{});"
        "CREATE TEMP TABLE cp_extra (kind TEXT NOT NULL, run_id INTEGER NOT NULL, name TEXT NOT "
        "NULL, value REAL NOT NULL);"
        "CREATE TEMP TABLE cp_key (run_id INTEGER PRIMARY KEY, scenario_hash, scenario, seed, "
        "robots, policy, policy_version, policy_sha256, policy_config, policy_path, "
        "param_set_id, bound_ideal, bound_greedy, bound_dqn);"
        "CREATE TEMP TABLE cp_setup (run_id INTEGER PRIMARY KEY, setup_id INTEGER NOT NULL);",
        scalar_cols));
}
}  // namespace

void copy_runs(SQLite::Database& db, const RunSource& src, const std::string& pick,
               const std::string& campaign_map) {
    create_copy_tables(db);
    copy_param_sets(db, src, pick);
    copy_pivots(db, src, pick);
    copy_setups(db, src, pick);
    std::string scalars;
    for (const char* c : kScalarNames) scalars += fmt::format(", x.{}", c);
    db.exec(fmt::format(
        "INSERT INTO main.run_data (run_id, {0}) SELECT p.new, {1}, u.setup_id, r.run_number, "
        "r.status, r.completion_time, r.wait_steps, r.events, r.decisions, r.invalid_actions, "
        "r.trace_hash, r.wall_time{2} FROM {3} r JOIN {4} p ON p.old = r.run_id JOIN "
        "temp.cp_setup u ON u.run_id = p.new {5} LEFT JOIN temp.cp_scalar x ON x.run_id = p.new "
        "ORDER BY p.new",
        run_data_columns(), campaign_map.empty() ? "r.campaign_id" : "c.new", scalars, src.run,
        pick, campaign_map.empty() ? "" : "JOIN " + campaign_map + " c ON c.old = r.campaign_id"));
    copy_extras(db);
    for (const char* t : kCopyTables) db.exec(fmt::format("DROP TABLE temp.{}", t));
}

namespace {
// Version 1 or 2 -> 3 inside the caller's write transaction: the old tables are renamed, the
// new schema created, every run copied with its id (so campaign_run keeps pointing at it).
void migrate(SQLite::Database& db, int version) {
    const bool links = db.tableExists("campaign_run");
    db.exec(
        "DROP VIEW IF EXISTS run_vs_bound; DROP VIEW IF EXISTS summary; "
        "DROP VIEW IF EXISTS summary_bounds; DROP VIEW IF EXISTS run_config;"
        "DROP INDEX IF EXISTS run_by_campaign; DROP INDEX IF EXISTS run_by_key;"
        "DROP INDEX IF EXISTS campaign_run_by_index;"
        "ALTER TABLE run RENAME TO old_run; ALTER TABLE run_param RENAME TO old_run_param;"
        "ALTER TABLE lower_bound RENAME TO old_lower_bound; ALTER TABLE scalar RENAME TO "
        "old_scalar;");
    if (links) db.exec("ALTER TABLE campaign_run RENAME TO old_campaign_run");
    db.exec(kSchemaSql);
    db.exec(
        "CREATE TEMP TABLE mig_pick (old INTEGER PRIMARY KEY, new INTEGER NOT NULL);"
        "INSERT INTO temp.mig_pick SELECT run_id, run_id FROM main.old_run;");
    copy_runs(db,
              RunSource{"main.old_run", "main.old_run_param", "main.old_lower_bound",
                        "main.old_scalar", version},
              "temp.mig_pick", "");
    if (links) {
        insert_campaign_links(db,
                              "SELECT campaign_name, run_key, run_id, run_index, experiment "
                              "FROM main.old_campaign_run");
        db.exec("DROP TABLE old_campaign_run");
    }
    db.exec(
        "DROP TABLE old_scalar; DROP TABLE old_lower_bound; DROP TABLE old_run_param; "
        "DROP TABLE old_run; DROP TABLE temp.mig_pick;");
}
// Version 3 -> 4 inside the caller's write transaction: campaign_run becomes the view of
// campaign_run_data (names as ids, the key as its 32 bytes) with the same rows.
void migrate_links(SQLite::Database& db) {
    db.exec(
        "DROP INDEX IF EXISTS campaign_run_by_index;"
        "ALTER TABLE campaign_run RENAME TO old_campaign_run;");
    db.exec(kSchemaSql);
    insert_campaign_links(db,
                          "SELECT campaign_name, run_key, run_id, run_index, experiment "
                          "FROM main.old_campaign_run");
    db.exec("DROP TABLE old_campaign_run");
}
// Version 4 (or 3, after migrate_links) -> 5 inside the caller's write transaction: the
// robot-failure scalars become run_data columns (appended last, as schema.sql has them, NULL
// for every stored run: none had failures) and the scalar view is redefined with them.
void migrate_failure_scalars(SQLite::Database& db) {
    std::set<std::string> has;
    {
        SQLite::Statement info(db, "PRAGMA table_info(run_data)");
        while (info.executeStep()) has.insert(info.getColumn(1).getString());
    }
    for (std::size_t i = kCommScalarsEnd; i < kScalars; ++i)
        if (!has.count(kScalarNames[i]))
            db.exec(fmt::format("ALTER TABLE run_data ADD COLUMN {} REAL", kScalarNames[i]));
    db.exec("DROP VIEW IF EXISTS scalar");
    db.exec(kSchemaSql);
}

// An empty file, or one with a schema version, or with seqalloc's `run` (a table before
// version 4, a view since): the file's user_version into `version`.
bool looks_like_results(SQLite::Database& db, int& version) {
    version = db.execAndGet("PRAGMA user_version").getInt();
    if (version != 0) return true;
    return db.execAndGet("SELECT count(*) FROM sqlite_master").getInt() == 0 ||
           db.execAndGet("SELECT count(*) FROM sqlite_master WHERE name = 'run'").getInt() != 0;
}
// Switches the file to WAL. A connection that reads while another writes gets SQLITE_BUSY at
// once, not after the busy timeout (SQLite's rule against deadlock when a reader would upgrade),
// so two processes opening a new file together retry for up to the busy timeout.
void wal_mode(SQLite::Database& db) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    for (;;) {
        try {
            db.exec("PRAGMA journal_mode = WAL");
            return;
        } catch (const SQLite::Exception& e) {
            if (e.getErrorCode() != SQLITE_BUSY || std::chrono::steady_clock::now() > until) throw;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    }
}
}  // namespace

ResultStore::ResultStore(const std::string& path) : path_(path) {
    check_db_name(path, "database");  // so OPEN_URI below reads every accepted name as a file
    try {
        // URIs on, for merge's read-only ATTACH of its inputs (read_only_uri).
        db_ = std::make_unique<SQLite::Database>(
            path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE | SQLite::OPEN_URI);
        db_->setBusyTimeout(10000);
        db_->createFunction("seqalloc_typed_param", 2, true, nullptr, &typed_param_sql);
        db_->createFunction("seqalloc_param_hash", 2, true, nullptr, nullptr, &param_hash_step,
                            &param_hash_final);
        define_run_key_function(*db_);
        // Identify the file before changing anything in it (WAL mode is written to the file).
        int version = 0;
        if (!looks_like_results(*db_, version)) {
            // Another process may be creating the schema this moment (its tables are there, its
            // version not yet): look again under the write lock, which waits for its commit.
            SQLite::Transaction look(*db_, SQLite::TransactionBehavior::IMMEDIATE);
            if (!looks_like_results(*db_, version))
                throw std::runtime_error(fmt::format("{}: not a seqalloc results database", path));
        }
        if (version != 0 && (version < kOldestSchemaVersion || version > kSchemaVersion))
            throw std::runtime_error(
                fmt::format("{}: schema version {}, this seqalloc reads versions {} to {}", path,
                            version, kOldestSchemaVersion, kSchemaVersion));
        if (version != 0) check_sound(*db_, path);  // never add runs to a damaged file
        wal_mode(*db_);
        db_->exec("PRAGMA synchronous = NORMAL");
        db_->exec("PRAGMA foreign_keys = ON");
        if (version != kSchemaVersion) open_schema();
    } catch (const SQLite::Exception& e) {
        rethrow_naming(e, path);  // not a database: the caller's bad input; else a database error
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
    if (version == 1 || version == 2) {
        migrate(*db_, version);
    } else if (version == 3 || version == 4) {
        if (version == 3 && db_->tableExists("campaign_run")) migrate_links(*db_);
        migrate_failure_scalars(*db_);
    } else {
        db_->exec(kSchemaSql);
    }
    db_->exec(fmt::format("PRAGMA user_version = {}", kSchemaVersion));
    tx.commit();
}

ResultStore::~ResultStore() = default;

void ResultStore::prepare() {
    std::string marks = "?";
    for (std::size_t i = 0; i < 11 + kScalars; ++i) marks += ",?";
    ins_run_ = std::make_unique<SQLite::Statement>(
        *db_, fmt::format("INSERT INTO run_data (run_id, {}) VALUES (NULL,{})", run_data_columns(),
                          marks.substr(2)));
    find_set_ = std::make_unique<SQLite::Statement>(
        *db_, "SELECT param_set_id FROM param_set WHERE hash = ?");
    ins_set_ = std::make_unique<SQLite::Statement>(*db_, "INSERT INTO param_set (hash) VALUES (?)");
    std::string match = setup_match("s", "k");
    for (std::size_t at = match.find("k."); at != std::string::npos; at = match.find("k.", at)) {
        const std::size_t end = match.find(' ', at);
        match.replace(at, (end == std::string::npos ? match.size() : end) - at, "?");
    }
    find_setup_ = std::make_unique<SQLite::Statement>(
        *db_, fmt::format("SELECT MIN(setup_id) FROM setup s WHERE {}", match));
    std::string setup_marks = "?";
    for (int i = 1; i < 13; ++i) setup_marks += ",?";
    ins_setup_ = std::make_unique<SQLite::Statement>(
        *db_, fmt::format("INSERT INTO setup ({}) VALUES ({})", setup_columns(""), setup_marks));
    ins_bound_ = std::make_unique<SQLite::Statement>(
        *db_, "INSERT INTO lower_bound_extra (run_id, name, value) VALUES (?, ?, ?)");
    ins_scalar_ = std::make_unique<SQLite::Statement>(
        *db_, "INSERT INTO scalar_extra (run_id, name, value) VALUES (?, ?, ?)");
    find_copies_ = std::make_unique<SQLite::Statement>(
        *db_,
        fmt::format("SELECT count(*) FROM run WHERE {} AND run_number = ?7", kRunIdentitySql));
}

namespace {
void bind_identity(SQLite::Statement& st, const RunRecord& rec) {
    st.bind(1, rec.scenario_hash);
    st.bind(2, rec.scenario->name);
    st.bind(3, rec.policy);
    st.bind(4, rec.policy_config);
    st.bind(5, rec.scenario->model.robots);
    st.bind(6, static_cast<std::int64_t>(rec.scenario->seed));
}
}  // namespace

std::int64_t ResultStore::stored_copies(const RunRecord& rec) {
    bind_identity(*find_copies_, rec);
    find_copies_->bind(7, static_cast<std::int64_t>(rec.run_number));
    find_copies_->executeStep();
    const std::int64_t n = find_copies_->getColumn(0).getInt64();
    find_copies_->reset();
    return n;
}

std::vector<std::uint64_t> stored_run_numbers(SQLite::Database& db, const RunRecord& rec,
                                              std::uint64_t first, std::uint64_t last) {
    SQLite::Statement q(db, fmt::format("SELECT DISTINCT run_number FROM run WHERE {} AND "
                                        "run_number BETWEEN ?7 AND ?8 ORDER BY run_number",
                                        kRunIdentitySql));
    bind_identity(q, rec);
    q.bind(7, static_cast<std::int64_t>(first));
    q.bind(8, static_cast<std::int64_t>(last));
    std::vector<std::uint64_t> out;
    while (q.executeStep()) out.push_back(static_cast<std::uint64_t>(q.getColumn(0).getInt64()));
    return out;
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
    last_setup_ = 0;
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

namespace {
// Binds a parameter value (a number or a text) to column i.
void bind_value(SQLite::Statement& st, int i, const StoredParam& p) {
    std::visit(
        [&](const auto& v) {
            if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::string>)
                st.bindNoCopy(i, v);
            else
                st.bind(i, v);
        },
        p.value);
}

bool same_params(const StoredParams& key, const StoredParams& a, const StoredParams* b) {
    const std::size_t nb = b ? b->size() : 0;
    if (key.size() != a.size() + nb) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (!(key[i] == a[i])) return false;
    for (std::size_t i = 0; i < nb; ++i)
        if (!(key[a.size() + i] == (*b)[i])) return false;
    return true;
}
}  // namespace

std::int64_t ResultStore::param_set_id(const StoredParams& params) {
    const std::string hash = param_set_hash(params);
    find_set_->bind(1, hash);
    if (find_set_->executeStep()) {
        const std::int64_t id = find_set_->getColumn(0).getInt64();
        find_set_->reset();
        return id;
    }
    find_set_->reset();
    ins_set_->bind(1, hash);
    ins_set_->exec();
    ins_set_->reset();
    const std::int64_t id = db_->getLastInsertRowid();
    if (params.empty()) return id;
    SQLite::Statement rows(*db_, rows_sql("param_set_row", "param_set_id", params.size()));
    int i = 1;
    for (const auto& p : params) {
        rows.bind(i++, id);
        rows.bindNoCopy(i++, p.name);
        bind_value(rows, i++, p);
    }
    rows.exec();
    return id;
}

// The setup row of a run: the previous run's when nothing differs, else found or added.
std::int64_t ResultStore::setup_id(const RunRecord& rec) {
    const ScenarioDef& s = *rec.scenario;
    StoredParams own;
    const StoredParams& sp = rec.scenario_params ? *rec.scenario_params : (own = stored_params(s));
    const double bounds[3] = {rec.bounds.ideal, rec.bounds.greedy, rec.bounds.dqn};
    SetupKey& k = last_key_;
    if (last_setup_ != 0 && k.scenario_hash == rec.scenario_hash && k.scenario == s.name &&
        k.seed == static_cast<std::int64_t>(s.seed) && k.robots == s.model.robots &&
        k.policy == rec.policy && k.policy_version == rec.policy_version &&
        k.policy_sha256 == rec.policy_sha256 && k.policy_config == rec.policy_config &&
        k.policy_path == rec.policy_path && std::equal(bounds, bounds + 3, k.bounds) &&
        same_params(k.params, sp, rec.policy_params))
        return last_setup_;
    last_setup_ = 0;
    k = SetupKey{rec.scenario_hash,
                 s.name,
                 rec.policy,
                 rec.policy_version,
                 rec.policy_sha256,
                 rec.policy_config,
                 rec.policy_path,
                 static_cast<std::int64_t>(s.seed),
                 s.model.robots,
                 {bounds[0], bounds[1], bounds[2]},
                 sp};
    if (rec.policy_params)
        k.params.insert(k.params.end(), rec.policy_params->begin(), rec.policy_params->end());
    const std::int64_t set = param_set_id(k.params);
    auto bind_key = [&](SQLite::Statement& st) {
        st.bindNoCopy(1, k.scenario_hash);
        st.bindNoCopy(2, k.scenario);
        st.bind(3, k.seed);
        st.bind(4, k.robots);
        st.bindNoCopy(5, k.policy);
        st.bindNoCopy(6, k.policy_version);
        st.bindNoCopy(7, k.policy_sha256);
        st.bindNoCopy(8, k.policy_config);
        st.bindNoCopy(9, k.policy_path);
        st.bind(10, set);
        for (int i = 0; i < 3; ++i) st.bind(11 + i, k.bounds[i]);  // NaN binds as NULL
    };
    bind_key(*find_setup_);
    std::int64_t id = 0;
    if (find_setup_->executeStep() && !find_setup_->getColumn(0).isNull())
        id = find_setup_->getColumn(0).getInt64();
    find_setup_->reset();
    if (id == 0) {
        bind_key(*ins_setup_);
        ins_setup_->exec();
        ins_setup_->reset();
        id = db_->getLastInsertRowid();
    }
    last_setup_ = id;
    return id;
}

namespace {
// One lower_bound_extra or scalar_extra row (`st` inserts (run_id, name, value)).
void add_extra(SQLite::Statement& st, std::int64_t run_id, const std::string& name, double value) {
    st.bind(1, run_id);
    st.bind(2, name);
    st.bind(3, value);
    st.exec();
    st.reset();
}
}  // namespace

std::int64_t ResultStore::add_run(std::int64_t campaign_id, const RunRecord& rec) {
    const RunResult& r = rec.result;
    const std::int64_t setup = setup_id(rec);
    auto& st = *ins_run_;
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    st.bind(2, setup);
    st.bind(3, static_cast<std::int64_t>(rec.run_number));
    st.bind(4, to_string(r.status));
    st.bind(5, r.completion_steps);
    st.bind(6, r.wait_steps);
    st.bind(7, static_cast<std::int64_t>(r.events));
    st.bind(8, static_cast<std::int64_t>(r.decisions));
    st.bind(9, static_cast<std::int64_t>(r.invalid_actions));
    char hash[17];
    fmt::format_to_n(hash, sizeof hash, "{:016x}", r.trace_hash);
    hash[16] = '\0';
    st.bind(10, hash);
    st.bind(11, rec.wall_time_s);
    // The scalars, in kScalarNames order; the communication ones only when comm != ideal, the
    // failure ones only when the scenario has failures on.
    const CommStats& c = r.comm;
    const FailureStats& f = r.failure;
    const double scalars[kScalars] = {
        r.hold_steps,
        static_cast<double>(r.rounds),
        static_cast<double>(r.total_load),
        static_cast<double>(r.rejections[1]),
        static_cast<double>(r.rejections[2] + r.rejections[3]),
        static_cast<double>(r.rejections[4]),
        double(c.rounds),
        double(c.messages),
        double(c.messages_delivered),
        double(c.messages_lost),
        double(c.transmissions),
        double(c.collisions),
        double(c.bytes),
        c.latency_mean_steps,
        c.latency_p95_steps,
        c.protocol_wait_steps,
        double(c.stale_decisions),
        double(c.estimated_actions),
        double(f.failures),
        double(f.repairs),
        double(f.tasks_lost),
        double(f.tasks_released),
        f.work_lost_steps,
        double(f.splits),
        f.split_steps,
        f.split_max_steps,
    };
    const bool comm = rec.scenario->comm.mode != comm::CommMode::ideal;
    const bool failures = rec.scenario->failure.on();
    for (std::size_t i = 0; i < kScalars; ++i) {
        const int col = 12 + static_cast<int>(i);
        const bool stored = i < kFixedScalars || (i < kCommScalarsEnd ? comm : failures);
        if (stored)
            st.bind(col, scalars[i]);
        else
            st.bind(col);  // NULL
    }
    st.exec();
    st.reset();
    const std::int64_t id = db_->getLastInsertRowid();
    // The failure bound depends on the scenario only, but setup's identity (its UNIQUE
    // columns) has the three bounds of version 4: it is a lower_bound_extra row of the run.
    if (failures && std::isfinite(rec.bounds.failure))
        add_extra(*ins_bound_, id, kFailureBound, rec.bounds.failure);
    if (std::isfinite(rec.instance_bound))
        add_extra(*ins_bound_, id, kInstanceBound, rec.instance_bound);
    for (const auto& [name, value] : rec.extra_bounds) add_extra(*ins_bound_, id, name, value);
    for (const auto& [name, value] : rec.extra_scalars) add_extra(*ins_scalar_, id, name, value);
    return id;
}

}  // namespace seqalloc
