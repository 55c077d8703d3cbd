// results/campaign_store.hpp — which stored run is which run of which campaign.
//
// The table campaign_run (created here with CREATE ... IF NOT EXISTS; docs/campaigns.md)
// maps a campaign's run identity (CampaignRun::key) to its row in `run`. Its primary key
// (campaign_name, run_key) is what makes a campaign resumable and a run impossible to
// store twice; a run's rows and its campaign_run row go in one transaction.
//
//   ensure_campaign_schema(store.db());
//   auto done = stored_run_keys(store.db(), "paper");
//   CampaignRunWriter w(store.db());
//   w.add("paper", run.key, run_id, run.index, point.experiment);
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_set>

namespace SQLite {
class Database;
class Statement;
}  // namespace SQLite

namespace seqalloc {

void ensure_campaign_schema(SQLite::Database& db);
std::unordered_set<std::string> stored_run_keys(SQLite::Database& db,
                                                const std::string& campaign_name);
std::size_t stored_run_count(SQLite::Database& db, const std::string& campaign_name);

class CampaignRunWriter {
public:
    explicit CampaignRunWriter(SQLite::Database& db);
    ~CampaignRunWriter();
    void add(const std::string& campaign_name, const std::string& run_key, std::int64_t run_id,
             std::size_t run_index, const std::string& experiment);
    // Whether the run is stored already (by another process writing the same campaign).
    bool has(const std::string& campaign_name, const std::string& run_key);

private:
    std::unique_ptr<SQLite::Statement> ins_, has_;
};

}  // namespace seqalloc
