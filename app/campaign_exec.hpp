// app/campaign_exec.hpp — a campaign made ready to run: plugins loaded, scenarios and
// policies deduplicated for the BatchRunner, and the one database writer that commits
// finished runs in batches (each run's rows and its campaign_run row together).
//
// Shared by the threaded runner (cmd_campaign.cpp) and the MPI launcher (campaign_mpi.cpp).
#pragma once
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/campaign/campaign.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/runtime/batch_runner.hpp"
#include "results/campaign_store.hpp"
#include "results/result_store.hpp"

namespace seqalloc::cli {

// A set of a campaign's run indices, one bit each (10^7 runs: 1.25 MB), read in order.
class RunIndexSet {
public:
    class const_iterator {
    public:
        using iterator_category = std::forward_iterator_tag;
        using value_type = std::size_t;
        using difference_type = std::ptrdiff_t;
        using pointer = const std::size_t*;
        using reference = std::size_t;
        const_iterator() = default;
        const_iterator(const std::vector<bool>* bits, std::size_t i) : bits_(bits), i_(i) {
            skip();
        }
        std::size_t operator*() const { return i_; }
        const_iterator& operator++() {
            ++i_;
            skip();
            return *this;
        }
        const_iterator operator++(int) {
            const_iterator old = *this;
            ++*this;
            return old;
        }
        bool operator==(const const_iterator& o) const { return i_ == o.i_; }

    private:
        void skip() {
            while (bits_ && i_ < bits_->size() && !(*bits_)[i_]) ++i_;
        }
        const std::vector<bool>* bits_ = nullptr;
        std::size_t i_ = 0;
    };

    RunIndexSet() = default;
    explicit RunIndexSet(std::size_t runs) : bits_(runs) {}
    void insert(std::size_t i) {
        if (!bits_[i]) ++count_;
        bits_[i] = true;
    }
    std::size_t size() const noexcept { return count_; }
    bool empty() const noexcept { return count_ == 0; }
    const_iterator begin() const { return {&bits_, 0}; }
    const_iterator end() const { return {&bits_, bits_.size()}; }

private:
    std::vector<bool> bits_;
    std::size_t count_ = 0;
};

struct PreparedCampaign {
    Campaign campaign;
    Shard shard;
    std::vector<std::unique_ptr<PolicyLibrary>> libraries;
    std::vector<ScenarioDef> scenarios;         // distinct scenarios
    std::vector<std::string> scenario_hashes;   // ScenarioDef::hash() of each
    std::vector<StoredParams> scenario_params;  // stored_params() of each
    std::vector<LowerBounds> bounds;            // of each scenario
    std::vector<PolicySpec> policies;         // distinct (plugin, options); config_text as written
    std::vector<StoredParams> policy_params;  // policy_file_params() of each (model_sha256)
    std::vector<int> point_scenario, point_policy;  // per point; point_policy = -1 when unavailable
    std::vector<std::string> missing_policies;      // optional policies whose plugin was not found
    RunIndexSet in_scope;              // run indices of this shard with an available policy
    std::size_t runs_unavailable = 0;  // runs of this shard skipped for a missing optional plugin

    Job job_of(std::size_t run_index) const;
};

// Loads the file, the plugins (creating one instance per spec to check its options) and
// computes the bounds. Throws InputError / PluginError; touches no database. A dry run
// (`start_policies` false) creates no policy: the options are checked against the plugins'
// declarations only, so no policy code runs (no constructor, no Python import).
PreparedCampaign prepare_campaign(const std::string& file, Shard shard, bool start_policies = true);
// The same for a campaign loaded already (load_campaign).
PreparedCampaign prepare_campaign(Campaign campaign, Shard shard, bool start_policies = true);

// Refuses (InputError, exit 2) to resume a campaign whose runs stored in `db` used another
// stream layout (kStreamLayout, core/base/streams.hpp): their results and this build's would mix.
// Opens the database read-only, before anything is written; a missing or empty file passes.
void check_stream_layout(const Campaign& campaign, const std::string& db);

// The single writer. Commits at least every `commit_seconds` or `commit_runs` runs; a run's rows
// and its campaign_run row are in one transaction, and the campaign row comes with the first
// run, so a campaign that fails before storing anything leaves nothing behind. Destroyed during
// an exception, it rolls back what is not committed. A run another process stored meanwhile
// (two campaigns on one database) is skipped, not stored twice.
class CampaignWriter {
public:
    CampaignWriter(const PreparedCampaign& prep, ResultStore& store,
                   const std::string& command_line);
    ~CampaignWriter();
    // The runs of `prep.in_scope` that are not stored yet, in campaign order.
    const RunIndexSet& todo() const noexcept { return todo_; }
    std::size_t skipped() const noexcept { return skipped_; }
    // Runs of todo() that another process stored while this one ran (not stored again).
    std::size_t taken_by_others() const noexcept { return taken_; }
    std::int64_t campaign_id() const noexcept { return campaign_id_; }  // 0 until a run is written
    void add(std::size_t run_index, const RunResult& result, double wall_time_s,
             double instance_bound);
    void flush();  // commit what is pending
    std::size_t written() const noexcept { return written_; }

    double commit_seconds = 0.5;
    std::size_t commit_runs = 2000;

private:
    const PreparedCampaign& prep_;
    ResultStore& store_;
    CampaignRunWriter links_;
    std::optional<ResultStore::Tx> tx_;
    RunIndexSet todo_;
    std::size_t skipped_ = 0, written_ = 0, pending_ = 0, taken_ = 0;
    CampaignInfo info_;  // the campaign row, inserted with the first run written
    int uncaught_ = 0;   // std::uncaught_exceptions() at construction
    std::int64_t campaign_id_ = 0;
    double tx_started_ = 0;
    RunRecord rec_;
};

class Progress;

// On stderr, one note per optional policy skipped (prep.missing_policies).
void note_missing_policies(const PreparedCampaign& prep);

// The closing summary (one JSON object, or text) of a campaign invocation: `ranks` = 1 for
// the threaded runner, the MPI world size otherwise.
void print_campaign_summary(const PreparedCampaign& prep, const CampaignWriter& writer,
                            const std::string& db, double wall_s, int threads, int ranks,
                            bool json);

// Simulates writer.todo() in this process (a BatchRunner of `threads` threads) and hands
// every result to the writer in campaign order. Does not flush the writer.
void run_local(const PreparedCampaign& prep, CampaignWriter& writer, int threads,
               Progress& progress);

}  // namespace seqalloc::cli
