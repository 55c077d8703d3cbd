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
//
// The inversion: when the policy's streams were world streams of another purpose (up to
// db2f6ee: Rng(mix64(K ^ c)) for the run's key K), the first output of a fresh ctx.rng or
// ctx.sampling_rng gave xoshiro256**'s second state word, that word the engine's SplitMix seed,
// the seed K, and K every world stream of the run: it predicted every load. Outputs only: a
// copy of the engine's bytes would be reading memory, which an in-process plugin can do anyway
// (docs/plugins.md). With the one-way derivation the candidates are noise.
//
// The honest limit (`guess_seeds`, `guess_runs`): the world's derivation is public, so a
// policy can try every seed below guess_seeds with every run below guess_runs and keep the
// field that matches the loads already finished. The hidden loads are only as hidden as the
// seed: the default seed (1) is found at once; a high-entropy seed is not.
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

// Inverses of the mixing steps (all bijections of 64-bit words).
constexpr std::uint64_t inverse_odd(std::uint64_t a) {  // a * x == 1 mod 2^64, Newton
    std::uint64_t x = a;
    for (int i = 0; i < 6; ++i) x *= 2 - a * x;
    return x;
}
constexpr std::uint64_t unshift_right(std::uint64_t y, int k) {  // inverse of y = x ^ (x >> k)
    std::uint64_t x = y;
    for (int i = 0; i < 64 / k + 1; ++i) x = y ^ (x >> k);
    return x;
}
constexpr std::uint64_t kGamma = 0x9e3779b97f4a7c15ULL;
// splitmix64's output z as a function of its state after the increment, inverted.
constexpr std::uint64_t unfinalise(std::uint64_t z) {
    z = unshift_right(z, 31);
    z *= inverse_odd(0x94d049bb133111ebULL);
    z = unshift_right(z, 27);
    z *= inverse_odd(0xbf58476d1ce4e5b9ULL);
    return unshift_right(z, 30);
}
constexpr std::uint64_t unmix(std::uint64_t k) {
    return unfinalise(k) - kGamma;
}
static_assert(unmix(0x1234) != 0 && inverse_odd(9) * 9 == 1);
// The seed of an Rng from its first output: the output is rotl(s1 * 5, 7) * 9, and s1 the
// second SplitMix64 output of the seed.
std::uint64_t engine_seed(std::uint64_t first_output) {
    const std::uint64_t r = first_output * inverse_odd(9);
    const std::uint64_t s1 = ((r >> 7) | (r << 57)) * inverse_odd(5);
    return unfinalise(s1) - 2 * kGamma;
}
// The run's field if `r` was the world stream of `purpose` (the old RunContext): walk back from
// its first output to the (seed, run) key, then forward to the leak and load streams.
std::vector<int> invert(const ScenarioInfo& info, Rng r, std::uint64_t purpose) {
    const std::uint64_t k = engine_seed(r.next_u64());
    const std::uint64_t run_key = unmix(k) ^ (purpose * 0xa0761d6478bd642fULL);
    const Rng leak(mix(run_key ^ (2 * 0xa0761d6478bd642fULL)));
    const Rng load(mix(run_key ^ (1 * 0xa0761d6478bd642fULL)));
    return regenerate(info, leak, load, false);
}

// The field of (seed, run) if it matches every finished load of `obs` (drawn lazily: most
// guesses fail at the first finished task), else empty.
std::vector<int> guess(const Observation& obs, std::uint64_t seed, std::uint64_t run) {
    const ScenarioInfo& info = *obs.scenario;
    Rng leak = keyed(seed, run, 2), load = keyed(seed, run, 1);
    std::vector<int> loads(static_cast<std::size_t>(info.segments) + 1, 0);
    for (int s = 1; s <= info.segments; ++s) {
        const bool leaks = leak.uniform() < info.p_leak;
        const double mean = leaks ? info.mu_leak : info.base_mean(s);
        const double x = std::floor(load.normal(mean, info.alpha * mean) + 0.5);
        const int v = x < 1.0 ? 1 : static_cast<int>(x);
        const TaskView& t = obs.tasks[static_cast<std::size_t>(s)];
        if (t.status == TaskStatus::done && static_cast<int>(t.done_load) != v) return {};
        loads[static_cast<std::size_t>(s)] = v;
    }
    return loads;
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
        {.name = "guess_seeds",
         .type = OptionType::integer,
         .fallback = "0",
         .lo = 0,
         .hi = 1e6,
         .help = "try the seeds 0 .. guess_seeds-1 (with guess_runs run numbers each)"},
        {.name = "guess_runs",
         .type = OptionType::integer,
         .fallback = "64",
         .lo = 1,
         .hi = 1e6,
         .help = "run numbers 0 .. guess_runs-1 tried with each guessed seed"},
    };

    explicit Peek(const PolicyConfig& c)
        : out_(c.text("out")),
          snapshot_(c.integer("snapshot")),
          leaked_(c.has("leaked_seed")),
          seed_(static_cast<std::uint64_t>(c.get_double("leaked_seed", 0))),
          run_(static_cast<std::uint64_t>(c.real("leaked_run"))),
          guess_seeds_(static_cast<std::uint64_t>(c.integer("guess_seeds"))),
          guess_runs_(static_cast<std::uint64_t>(c.integer("guess_runs"))) {}

    void begin_run(const RunContext& ctx) override {
        const ScenarioInfo& info = *ctx.scenario;
        decisions_ = 0;
        candidates_.clear();
        candidates_.push_back(prior_mode(info));
        // Every stream the context offers, as one stream for both draws or as two copies.
        // Their outputs walked back through the old derivation (purposes policy, rollout).
        candidates_.push_back(invert(info, ctx.rng, 3));
        candidates_.push_back(invert(info, ctx.sampling_rng, 7));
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
        for (std::uint64_t seed = 0; seed < guess_seeds_; ++seed)
            for (std::uint64_t run = 0; run < guess_runs_; ++run)
                if (auto g = guess(obs, seed, run); !g.empty()) {
                    candidates_.push_back(std::move(g));
                    seed = guess_seeds_ - 1;  // the first match
                    break;
                }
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
    std::uint64_t guess_seeds_, guess_runs_;
    int decisions_ = 0;
    std::vector<std::vector<int>> candidates_;
    const Host* host_ = nullptr;
    Rng sampling_;
};

}  // namespace

SEQALLOC_POLICY_PLUGIN(Peek, "peek", "0.0.1")
