// results/run_writer.hpp — the results database as a batch of runs (results/run_batch.hpp) and
// `seqalloc optimum` write it.
#pragma once
#include <chrono>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "results/result_store.hpp"
#include "results/store_target.hpp"

namespace seqalloc {

// The database side of one `seqalloc run` (or `seqalloc optimum`): the file is opened at the first finished run (so a
// policy that fails on its first run leaves no file), runs are committed in batches (every
// 0.5 s or 2000 runs, so another writer can interleave), an error rolls back the batch under way.
// A run whose identity (kRunIdentitySql and its run number) is stored already is not stored
// again (another process may have stored it meanwhile), unless `again`: then it is stored with
// the scalar `attempt` = how many copies there are with it (2, 3, ...).
class RunWriter {
public:
    RunWriter(std::string path, CampaignInfo info, bool again = false)
        : path_(std::move(path)), info_(std::move(info)), again_(again) {}
    ~RunWriter() {
        if (std::uncaught_exceptions() > uncaught_) return;  // tx_ rolls back
        try {
            flush();
        } catch (...) {
        }
    }
    void add(RunRecord& rec) {
        if (!store_) store_ = open_store(path_);
        if (!tx_) {
            tx_.emplace(store_->begin());
            started_ = now_seconds();
        }
        // Checked under the write lock (the transaction is IMMEDIATE).
        const std::int64_t copies = store_->stored_copies(rec);
        if (copies > 0 && !again_) {
            ++skipped_;
        } else {
            if (campaign_id_ == 0) campaign_id_ = store_->add_campaign(info_);
            if (copies > 0) rec.extra_scalars.emplace_back("attempt", double(copies + 1));
            store_->add_run(campaign_id_, rec);
            if (copies > 0) rec.extra_scalars.pop_back();
            ++stored_;
        }
        if (++pending_ >= 2000 || now_seconds() - started_ >= 0.5) flush();
    }
    void flush() {
        if (tx_) tx_->commit();
        tx_.reset();
        pending_ = 0;
    }
    std::int64_t campaign_id() const noexcept { return campaign_id_; }
    std::size_t stored() const noexcept { return stored_; }
    // Runs not stored because they were there already (by another process meanwhile).
    std::size_t skipped() const noexcept { return skipped_; }
    const std::string& path() const noexcept { return path_; }

private:
    static double now_seconds() {
        return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
            .count();
    }
    std::string path_;
    CampaignInfo info_;
    std::unique_ptr<ResultStore> store_;
    std::optional<ResultStore::Tx> tx_;
    std::int64_t campaign_id_ = 0;
    bool again_ = false;
    std::size_t stored_ = 0, skipped_ = 0, pending_ = 0;
    double started_ = 0;
    int uncaught_ = std::uncaught_exceptions();
};

}  // namespace seqalloc
