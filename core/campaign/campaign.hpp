// core/campaign/campaign.hpp — campaign files: fixed keys plus sweeps, expanded into numbered runs.
//
// A campaign file is INI (docs/campaigns.md):
//
//   [campaign]
//   name = smoke
//   scenario = case1.ini          # relative to the campaign file; a list sweeps over files
//   policy = greedy, dqn?         # '?' = optional: skipped (noted) when the plugin is missing
//   robots = 3..6                 # any scenario key: a value, a list `a, b, c` or a range `lo..hi`
//   replications = 50             # runs 0..49 of every point
//   seed = 1
//   dqn.model = ../models/case1.bin   # an option for one policy (paths relative to the file)
//   policy_opt.verbose = 0            # an option for every policy
//
// A policy given as a path to a .so is relative to the campaign file too, as scenario files
// and model options are.
//
// How a model is made when it is missing (`seqalloc campaign --train-missing` runs it, a
// campaign without the flag prints it before it starts), in [campaign] only, entries
// separated by ';':
//
//   train = ../results/paper/dqn_case1.bin: --policy dqn --scenario case1.ini
//
// Further sections ([fig11], ...) are experiments: each inherits the [campaign] keys and
// overrides or adds its own. Without such sections [campaign] itself is the one experiment.
//
// Expansion is deterministic: experiments in file order, then the cartesian product of the
// swept keys (the first key outermost), then the policy's own options, then replications
// (innermost). A run's identity (its key) is its scenario parameters, policy, policy options
// as written and run number; two experiments asking for the same run get it once.
//
//   Campaign c = load_campaign("scenarios/paper.ini");
//   for (std::size_t i : shard_runs(c, parse_shard("0/4"))) { const CampaignRun& r = c.runs[i]; }
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/config/sha256.hpp"

namespace seqalloc {

using KeyValues = std::vector<std::pair<std::string, std::string>>;

struct CampaignPoint {
    std::string experiment;  // section name ("campaign" when there is only one)
    ScenarioDef scenario;    // validated
    std::string policy;      // plugin name or path, as written (without '?')
    // What to load: the name, or the path resolved against the campaign folder (the identity
    // keeps `policy` as written).
    std::string policy_resolved;
    bool policy_optional = false;  // written with a trailing '?'
    KeyValues policy_options;      // sorted by key; values as written
    // The same keys; file-like values resolved against the campaign folder.
    KeyValues policy_options_resolved;
    std::string
        policy_config_text;  // canonical "k=v;k=v" of policy_options (stored with every run)
};

struct CampaignRun {
    std::size_t index = 0;         // position in the expansion, 0-based
    std::size_t point = 0;         // index into Campaign::points
    std::uint64_t run_number = 0;  // replication number r: the task field comes from (seed, r)
    std::string key;               // SHA-256 (hex) of the run identity; unique within a campaign
};

// The runs of a campaign in expansion order, made when asked for: what is stored is one
// segment per point (its run numbers, less those an earlier point with the same identity has),
// so a campaign of ten million replications holds a few bytes, and a run's key (a SHA-256
// continued from its point's saved prefix state) is computed when the run is read. Indexing is
// O(log points).
class CampaignRuns {
public:
    class const_iterator {
    public:
        using value_type = CampaignRun;
        using difference_type = std::ptrdiff_t;
        const_iterator() = default;
        const_iterator(const CampaignRuns* runs, std::size_t i) : runs_(runs), i_(i) {}
        CampaignRun operator*() const { return (*runs_)[i_]; }
        const_iterator& operator++() {
            ++i_;
            return *this;
        }
        const_iterator operator++(int) {
            const_iterator old = *this;
            ++i_;
            return old;
        }
        bool operator==(const const_iterator& o) const { return i_ == o.i_; }

    private:
        const CampaignRuns* runs_ = nullptr;
        std::size_t i_ = 0;
    };

    std::size_t size() const noexcept { return size_; }
    bool empty() const noexcept { return size_ == 0; }
    CampaignRun operator[](std::size_t index) const;
    // The run without its key (no SHA-256): index, point and run number.
    CampaignRun locate(std::size_t index) const;
    CampaignRun back() const { return (*this)[size_ - 1]; }
    const_iterator begin() const { return {this, 0}; }
    const_iterator end() const { return {this, size_}; }

    // f(point, start, count) for each stretch of consecutive runs of one point, in order:
    // counts per point or experiment without a run (or its key) being made.
    template <class F>
    void for_each_segment(F&& f) const {
        for (std::size_t s = 0; s < segments_.size(); ++s)
            f(segments_[s].point, segments_[s].start,
              (s + 1 < segments_.size() ? segments_[s + 1].start : size_) - segments_[s].start);
    }

    // Point `point` (identity text `point_id`, see run_identity) runs run numbers first ..
    // first + count - 1 next. Points are added in order, each once.
    void add_point(std::string point_id);
    void add(std::size_t point, std::uint64_t first, std::uint64_t count);

private:
    struct Segment {
        std::size_t start = 0;  // the index of its first run
        std::size_t point = 0;
        std::uint64_t first = 0;
    };
    std::vector<Segment> segments_;
    // Per point, the SHA-256 state after its identity text: a key adds only "run=N\n".
    std::vector<std::shared_ptr<const Sha256Prefix>> point_prefixes_;
    std::size_t size_ = 0;
};

// A `train` entry: the model file and the `seqalloc train` arguments that make it.
struct ModelRecipe {
    std::string model;              // resolved against the campaign folder
    std::vector<std::string> args;  // as written, --scenario resolved; --out and --db not given
};

struct Campaign {
    std::string name;
    std::string path;  // the campaign file ("" when parsed from text)
    std::string text;  // the file verbatim
    std::vector<CampaignPoint> points;
    CampaignRuns runs;
    std::size_t duplicates_dropped = 0;  // runs asked for twice (by two experiments)
    std::vector<ModelRecipe> recipes;    // the `train` entries
};

// Policy option keys whose values name files (model, *_file, *_path, *_model): resolved
// against the campaign folder when relative.
bool is_file_option(const std::string& key);

// A model file some points' options name that does not exist, with the policies reading it
// and its `train` entry (nullptr when the campaign has none).
struct MissingModel {
    std::string model;  // resolved
    std::vector<std::string> policies;
    const ModelRecipe* recipe = nullptr;
};
// In the order the points first name them.
std::vector<MissingModel> missing_models(const Campaign& c);

// Reads and expands a campaign file; throws InputError naming the file, line and key.
Campaign load_campaign(const std::string& path);
// Same from text; relative paths are taken from base_dir; `origin` names the text in errors.
Campaign parse_campaign(const std::string& text, const std::string& base_dir,
                        const std::string& origin);

// One value of a campaign key into its list: "a, b, c", "lo..hi" (integers, inclusive) or
// a mix ("3..5, 9"). Throws InputError naming the key.
std::vector<std::string> expand_values(const std::string& key, const std::string& text);

// The canonical "k=v;k=v" text of policy options (in key order; "" when none), as stored
// in run.policy_config.
std::string join_options(const std::map<std::string, std::string>& options);

// The canonical identity text of a run (hashed into CampaignRun::key).
std::string run_identity(const CampaignPoint& point, std::uint64_t run_number);

// --shard i/N: part i (0-based, 0 <= i < N) of N. Run k belongs to part k mod N.
struct Shard {
    int index = 0;
    int count = 1;
};
Shard parse_shard(const std::string& text);  // throws InputError naming --shard
bool in_shard(std::size_t run_index, Shard s) noexcept;
std::vector<std::size_t> shard_runs(const Campaign& c, Shard s);

}  // namespace seqalloc
