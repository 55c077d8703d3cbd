// results/campaign_store.hpp — which stored run is which run of which campaign.
//
// The table campaign_run_data (schema version 4, docs/campaigns.md) maps a campaign's run
// identity (CampaignRun::key, stored as its 32 bytes; campaign and experiment names as ids)
// to its row in `run`; the view campaign_run gives it as version 3's rows (the key in hex).
// Its UNIQUE (name_id, run_key) is what makes a campaign resumable and a run impossible to
// store twice; a run's rows and its campaign_run row go in one transaction.
//
//   ensure_campaign_schema(store.db());
//   auto done = stored_run_keys(store.db(), "paper");
//   CampaignRunWriter w(store.db());
//   w.add("paper", run.key, run_id, run.index, point.experiment);
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <unordered_set>

namespace SQLite {
class Database;
class Statement;
}  // namespace SQLite

namespace seqalloc {

void ensure_campaign_schema(SQLite::Database& db);
// Whether the database has campaign links (version 4's view or an older file's table).
bool has_campaign_links(SQLite::Database& db, const std::string& schema = "main");
std::unordered_set<std::string> stored_run_keys(SQLite::Database& db,
                                                const std::string& campaign_name);
// Whether the campaign has a stored run (stops at the first).
bool any_stored_runs(SQLite::Database& db, const std::string& campaign_name);
// The stream layout (run_param `streams`, 1 when absent) of the campaign's first stored run, 0
// when it has none. One run is enough: a campaign is never resumed with another layout.
int stored_stream_layout(SQLite::Database& db, const std::string& campaign_name);

// A run key's 64 hex digits as its 32 bytes; throws std::invalid_argument when it is not one.
std::string run_key_bytes(const std::string& hex);
// Defines seqalloc_run_key(hex) (run_key_bytes in SQL, NULL when not a key) on `db`.
void define_run_key_function(SQLite::Database& db);
// Adds to main the campaign links `rows_sql` selects as version 3's columns (campaign_name,
// run_key as hex, run_id, run_index, experiment), sharing or adding the names; needs
// define_run_key_function. Inside the caller's transaction.
void insert_campaign_links(SQLite::Database& db, const std::string& rows_sql);

class CampaignRunWriter {
public:
    explicit CampaignRunWriter(SQLite::Database& db);
    ~CampaignRunWriter();
    void add(const std::string& campaign_name, const std::string& run_key, std::int64_t run_id,
             std::size_t run_index, const std::string& experiment);
    // Whether the run is stored already (by another process writing the same campaign).
    bool has(const std::string& campaign_name, const std::string& run_key);

private:
    // The id of a name in `table` (0 when missing and !create); remembered once found.
    std::int64_t name_id(std::map<std::string, std::int64_t>& known, SQLite::Statement& find,
                         SQLite::Statement& ins, const std::string& name, bool create);
    SQLite::Database& db_;
    std::unique_ptr<SQLite::Statement> ins_, has_, find_name_, ins_name_, find_exp_, ins_exp_;
    std::map<std::string, std::int64_t> names_, experiments_;
};

}  // namespace seqalloc
