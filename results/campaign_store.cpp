#include "results/campaign_store.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>

#include <stdexcept>

#include "results/schema_sql.hpp"

namespace seqalloc {

// Every statement of the schema is CREATE ... IF NOT EXISTS: re-running it adds what an
// older file lacks and changes nothing else.
void ensure_campaign_schema(SQLite::Database& db) {
    db.exec(kSchemaSql);
}

bool has_campaign_links(SQLite::Database& db, const std::string& schema) {
    SQLite::Statement q(db, fmt::format("SELECT count(*) FROM {}.sqlite_master WHERE type IN "
                                        "('table', 'view') AND name = 'campaign_run'",
                                        schema));
    q.executeStep();
    return q.getColumn(0).getInt() > 0;
}

std::unordered_set<std::string> stored_run_keys(SQLite::Database& db,
                                                const std::string& campaign_name) {
    std::unordered_set<std::string> keys;
    SQLite::Statement q(db, "SELECT run_key FROM campaign_run WHERE campaign_name = ?");
    q.bind(1, campaign_name);
    while (q.executeStep()) keys.insert(q.getColumn(0).getString());
    return keys;
}

bool any_stored_runs(SQLite::Database& db, const std::string& campaign_name) {
    SQLite::Statement q(db, "SELECT EXISTS (SELECT 1 FROM campaign_run WHERE campaign_name = ?)");
    q.bind(1, campaign_name);
    q.executeStep();
    return q.getColumn(0).getInt() != 0;
}

int stored_stream_layout(SQLite::Database& db, const std::string& campaign_name) {
    SQLite::Statement q(db,
                        "SELECT COALESCE((SELECT CAST(p.value AS INTEGER) FROM run_param p WHERE "
                        "p.run_id = c.run_id AND p.name = 'streams'), 1) FROM campaign_run c "
                        "WHERE c.campaign_name = ? ORDER BY c.run_id LIMIT 1");
    q.bind(1, campaign_name);
    return q.executeStep() ? q.getColumn(0).getInt() : 0;
}

namespace {
int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

// The 32 bytes of a 64-hex-digit key into out; false when `hex` is not one.
bool key_bytes(const char* hex, std::size_t n, std::string& out) {
    if (n != 64) return false;
    out.resize(32);
    for (std::size_t i = 0; i < 32; ++i) {
        const int hi = hex_digit(hex[2 * i]), lo = hex_digit(hex[2 * i + 1]);
        if (hi < 0 || lo < 0) return false;
        out[i] = static_cast<char>(hi * 16 + lo);
    }
    return true;
}

void run_key_sql(sqlite3_context* ctx, int, sqlite3_value** argv) {
    const auto* text = reinterpret_cast<const char*>(sqlite3_value_text(argv[0]));
    std::string out;
    if (!text || !key_bytes(text, static_cast<std::size_t>(sqlite3_value_bytes(argv[0])), out)) {
        sqlite3_result_null(ctx);
        return;
    }
    sqlite3_result_blob(ctx, out.data(), static_cast<int>(out.size()), SQLITE_TRANSIENT);
}
}  // namespace

std::string run_key_bytes(const std::string& hex) {
    std::string out;
    if (!key_bytes(hex.data(), hex.size(), out))
        throw std::invalid_argument("not a run key (64 hex digits): " + hex);
    return out;
}

void define_run_key_function(SQLite::Database& db) {
    db.createFunction("seqalloc_run_key", 1, true, nullptr, &run_key_sql);
}

void insert_campaign_links(SQLite::Database& db, const std::string& rows_sql) {
    db.exec("DROP TABLE IF EXISTS temp.cl_rows; CREATE TEMP TABLE cl_rows AS " + rows_sql);
    db.exec(
        "INSERT OR IGNORE INTO main.campaign_run_name (name) SELECT DISTINCT campaign_name FROM "
        "temp.cl_rows ORDER BY campaign_name;"
        "INSERT OR IGNORE INTO main.campaign_run_experiment (name) SELECT DISTINCT experiment "
        "FROM temp.cl_rows ORDER BY experiment;"
        "INSERT INTO main.campaign_run_data (run_id, name_id, run_key, run_index, experiment_id) "
        "SELECT l.run_id, n.name_id, seqalloc_run_key(l.run_key), l.run_index, e.experiment_id "
        "FROM temp.cl_rows l JOIN main.campaign_run_name n ON n.name = l.campaign_name "
        "JOIN main.campaign_run_experiment e ON e.name = l.experiment ORDER BY l.run_id;"
        "DROP TABLE temp.cl_rows;");
}

CampaignRunWriter::CampaignRunWriter(SQLite::Database& db)
    : db_(db),
      ins_(std::make_unique<SQLite::Statement>(
          db,
          "INSERT INTO campaign_run_data (run_id, name_id, run_key, run_index, experiment_id) "
          "VALUES (?,?,?,?,?)")),
      has_(std::make_unique<SQLite::Statement>(
          db, "SELECT 1 FROM campaign_run_data WHERE name_id = ? AND run_key = ?")),
      find_name_(std::make_unique<SQLite::Statement>(
          db, "SELECT name_id FROM campaign_run_name WHERE name = ?")),
      ins_name_(std::make_unique<SQLite::Statement>(
          db, "INSERT INTO campaign_run_name (name) VALUES (?)")),
      find_exp_(std::make_unique<SQLite::Statement>(
          db, "SELECT experiment_id FROM campaign_run_experiment WHERE name = ?")),
      ins_exp_(std::make_unique<SQLite::Statement>(
          db, "INSERT INTO campaign_run_experiment (name) VALUES (?)")) {}
CampaignRunWriter::~CampaignRunWriter() = default;

std::int64_t CampaignRunWriter::name_id(std::map<std::string, std::int64_t>& known,
                                        SQLite::Statement& find, SQLite::Statement& ins,
                                        const std::string& name, bool create) {
    if (const auto it = known.find(name); it != known.end()) return it->second;
    find.bind(1, name);
    std::int64_t id = find.executeStep() ? find.getColumn(0).getInt64() : 0;
    find.reset();
    if (id == 0 && create) {
        ins.bind(1, name);
        ins.exec();
        ins.reset();
        id = db_.getLastInsertRowid();
    }
    // Only ids that are committed or made by the caller's transaction are remembered; the
    // writer is dropped with that transaction when it rolls back.
    if (id != 0) known.emplace(name, id);
    return id;
}

void CampaignRunWriter::add(const std::string& campaign_name, const std::string& run_key,
                            std::int64_t run_id, std::size_t run_index,
                            const std::string& experiment) {
    const std::int64_t name = name_id(names_, *find_name_, *ins_name_, campaign_name, true);
    const std::int64_t exp = name_id(experiments_, *find_exp_, *ins_exp_, experiment, true);
    const std::string key = run_key_bytes(run_key);
    ins_->bind(1, static_cast<std::int64_t>(run_id));
    ins_->bind(2, name);
    ins_->bindNoCopy(3, key.data(), static_cast<int>(key.size()));
    ins_->bind(4, static_cast<std::int64_t>(run_index));
    ins_->bind(5, exp);
    ins_->exec();
    ins_->reset();
}

bool CampaignRunWriter::has(const std::string& campaign_name, const std::string& run_key) {
    const std::int64_t name = name_id(names_, *find_name_, *ins_name_, campaign_name, false);
    if (name == 0) return false;
    const std::string key = run_key_bytes(run_key);
    has_->bind(1, name);
    has_->bindNoCopy(2, key.data(), static_cast<int>(key.size()));
    const bool found = has_->executeStep();
    has_->reset();
    return found;
}

}  // namespace seqalloc
