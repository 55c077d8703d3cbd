#include "results/campaign_store.hpp"

#include <SQLiteCpp/SQLiteCpp.h>

#include "results/schema_sql.hpp"

namespace seqalloc {

// Every statement of the schema is CREATE ... IF NOT EXISTS: re-running it adds what an
// older file lacks (campaign_run) and changes nothing else.
void ensure_campaign_schema(SQLite::Database& db) {
    db.exec(kSchemaSql);
}

std::unordered_set<std::string> stored_run_keys(SQLite::Database& db,
                                                const std::string& campaign_name) {
    std::unordered_set<std::string> keys;
    SQLite::Statement q(db, "SELECT run_key FROM campaign_run WHERE campaign_name = ?");
    q.bind(1, campaign_name);
    while (q.executeStep()) keys.insert(q.getColumn(0).getString());
    return keys;
}

std::size_t stored_run_count(SQLite::Database& db, const std::string& campaign_name) {
    SQLite::Statement q(db, "SELECT count(*) FROM campaign_run WHERE campaign_name = ?");
    q.bind(1, campaign_name);
    q.executeStep();
    return static_cast<std::size_t>(q.getColumn(0).getInt64());
}

CampaignRunWriter::CampaignRunWriter(SQLite::Database& db)
    : ins_(
          std::make_unique<SQLite::Statement>(db,
                                              "INSERT INTO campaign_run (campaign_name, run_key, "
                                              "run_id, run_index, experiment) VALUES (?,?,?,?,?)")),
      has_(std::make_unique<SQLite::Statement>(
          db, "SELECT 1 FROM campaign_run WHERE campaign_name = ? AND run_key = ?")) {}
CampaignRunWriter::~CampaignRunWriter() = default;

void CampaignRunWriter::add(const std::string& campaign_name, const std::string& run_key,
                            std::int64_t run_id, std::size_t run_index,
                            const std::string& experiment) {
    ins_->bind(1, campaign_name);
    ins_->bind(2, run_key);
    ins_->bind(3, static_cast<std::int64_t>(run_id));
    ins_->bind(4, static_cast<std::int64_t>(run_index));
    ins_->bind(5, experiment);
    ins_->exec();
    ins_->reset();
}

bool CampaignRunWriter::has(const std::string& campaign_name, const std::string& run_key) {
    has_->bind(1, campaign_name);
    has_->bind(2, run_key);
    const bool found = has_->executeStep();
    has_->reset();
    return found;
}

}  // namespace seqalloc
