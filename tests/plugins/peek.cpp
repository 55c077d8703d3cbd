// A policy that tries to predict the loads of unfinished tasks from everything the public
// API hands it (RunContext, ScenarioInfo, Observation, Host, seqalloc/random.hpp), to check
// that none of it reaches the world's streams (§II: a load is known once its task is done).
//
// Its attack: regenerate the task field as the kernel draws it (per segment: leak with
// p_lek from one stream, a rounded Gaussian load from another) from every piece of
// seed-like material within reach, pick the candidate that best matches the loads of the
// tasks already done, and predict the unfinished ones with it. With the old RunContext
// (seed, run number) and the public stream keys this predicted every unfinished load.
// The test proves the attack works by handing it, through options, the seed and run number
// the old RunContext carried (`leaked_seed`, `leaked_run`): then it must predict them all.
// At its `snapshot`-th decision of a run it appends one line to `out`:
//   segment:predicted_load ...   for every task not done at that moment.
// It moves like greedy so that runs end.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <seqalloc/host.hpp>
#include <seqalloc/policy.hpp>
#include <string>
#include <vector>

namespace {

using namespace seqalloc;

// The kernel's draw of one task field (core/kernel/task_field.cpp), rebuilt from public parts.
std::vector<int> regenerate(const ScenarioInfo& info, Rng leak_rng, Rng load_rng, bool shared) {
    std::vector<int> loads(static_cast<std::size_t>(info.segments) + 1, 0);
    for (int s = 1; s <= info.segments; ++s) {
        const bool leaks = (shared ? load_rng : leak_rng).uniform() < info.p_leak;
        const double mean = leaks ? info.mu_leak : info.base_mean(s);
        const double r = std::floor(load_rng.normal(mean, info.alpha * mean) + 0.5);
        loads[static_cast<std::size_t>(s)] = r < 1.0 ? 1 : static_cast<int>(r);
    }
    return loads;
}

// The kernel's stream derivation (an attacker can read the source): it is useless without
// the seed and the run number, which no public route gives.
std::uint64_t mix(std::uint64_t x) {
    std::uint64_t s = x;
    return splitmix64(s);
}
Rng keyed(std::uint64_t seed, std::uint64_t run, std::uint64_t purpose) {
    std::uint64_t k = mix(seed);
    k = mix(k ^ (run * 0xd1342543de82ef95ULL + 1));
    return Rng(mix(k ^ (purpose * 0xa0761d6478bd642fULL)));
}

std::vector<int> prior_mode(const ScenarioInfo& info) {
    std::vector<int> loads(static_cast<std::size_t>(info.segments) + 1, 0);
    for (int s = 1; s <= info.segments; ++s)
        loads[static_cast<std::size_t>(s)] = static_cast<int>(std::lround(info.base_mean(s)));
    return loads;
}

class Peek final : public Policy {
public:
    static constexpr Option kOptions[] = {
        {.name = "out",
         .type = OptionType::path,
         .help = "file the predictions are appended to (required)"},
        {.name = "leaked_seed",
         .type = OptionType::integer,
         .lo = 0,
         .hi = 1e15,
         .help = "the seed, as the old RunContext gave it (test of the attack itself)"},
        {.name = "leaked_run",
         .type = OptionType::integer,
         .fallback = "0",
         .lo = 0,
         .hi = 1e15,
         .help = "the first run number; +1 per run"},
        {.name = "snapshot",
         .type = OptionType::integer,
         .fallback = "100",
         .lo = 1,
         .hi = 1e9,
         .help = "the decision of each run at which the unfinished loads are predicted"},
    };

    explicit Peek(const PolicyConfig& c)
        : out_(c.text("out")),
          snapshot_(c.integer("snapshot")),
          leaked_(c.has("leaked_seed")),
          seed_(static_cast<std::uint64_t>(c.get_double("leaked_seed", 0))),
          run_(static_cast<std::uint64_t>(c.real("leaked_run"))) {}

    void begin_run(const RunContext& ctx) override {
        const ScenarioInfo& info = *ctx.scenario;
        decisions_ = 0;
        candidates_.clear();
        candidates_.push_back(prior_mode(info));
        // Every stream the context offers, as one stream for both draws or as two copies.
        for (const Rng& r : {ctx.rng, ctx.sampling_rng}) {
            candidates_.push_back(regenerate(info, r, r, true));
            candidates_.push_back(regenerate(info, r, r, false));
            Rng d = r;  // seed-like numbers drawn from it, as seeds of fresh engines
            const std::uint64_t a = d.next_u64(), b = d.next_u64();
            candidates_.push_back(regenerate(info, Rng(a), Rng(b), false));
            candidates_.push_back(regenerate(info, Rng(a), Rng(a), true));
        }
        // Default-constructed and small seeds (a kernel that forgot to seed).
        for (std::uint64_t s : {0ULL, 1ULL, 2ULL})
            candidates_.push_back(regenerate(info, Rng(s), Rng(s + 1), false));
        // The scenario's own numbers as seeds.
        const auto h = static_cast<std::uint64_t>(info.segments) * 1000003ULL +
                       static_cast<std::uint64_t>(info.robots);
        candidates_.push_back(regenerate(info, Rng(h), Rng(h), true));
        if (leaked_)
            candidates_.push_back(
                regenerate(info, keyed(seed_, run_, 2), keyed(seed_, run_, 1), false));
        ++run_;
        host_ = ctx.host;
        sampling_ = ctx.sampling_rng;
    }

    void rank(const Observation& obs, ActionList& out) override {
        if (++decisions_ == snapshot_) predict(obs);
        for (int s : obs.free_tasks_within_reach()) {
            out.push_back({s - obs.position(), true});
            return;
        }
        if (obs.position() < obs.segments())
            out.push_back({obs.last_in_reach() - obs.position(), false});
    }

private:
    void predict(const Observation& obs) {
        // The host's route: a sandbox is filled from the priors with my own stream, so the
        // loads it would reveal are one more candidate drawn like the ones above.
        if (host_) (void)host_->make_sandbox(obs, sampling_);
        std::size_t best = 0;
        int best_hits = -1;
        for (std::size_t c = 0; c < candidates_.size(); ++c) {
            int hits = 0;
            for (int s = 1; s <= obs.segments(); ++s) {
                const TaskView& t = obs.tasks[static_cast<std::size_t>(s)];
                if (t.status == TaskStatus::done &&
                    static_cast<int>(t.done_load) == candidates_[c][static_cast<std::size_t>(s)])
                    ++hits;
            }
            if (hits > best_hits) best_hits = hits, best = c;
        }
        std::ofstream f(out_, std::ios::app);
        for (int s = 1; s <= obs.segments(); ++s)
            if (obs.tasks[static_cast<std::size_t>(s)].status != TaskStatus::done)
                f << s << ':' << candidates_[best][static_cast<std::size_t>(s)] << ' ';
        f << '\n';
    }

    std::string out_;
    int snapshot_;
    bool leaked_;
    std::uint64_t seed_, run_;
    int decisions_ = 0;
    std::vector<std::vector<int>> candidates_;
    const Host* host_ = nullptr;
    Rng sampling_;
};

}  // namespace

SEQALLOC_POLICY_PLUGIN(Peek, "peek", "0.0.1")
