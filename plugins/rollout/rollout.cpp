// plugins/rollout — multiagent one-step lookahead over a base policy (§IV-B, eqs. 15–17,
// Fig. 5; Bertsekas 2021). docs/rollout.md has the algorithm, the options and the results.
//
//   seqalloc run --policy rollout --scenario scenarios/case1.ini                  # greedy base
//   seqalloc run --policy rollout --policy-opt base=dqn --model case1.dqn ...     # DQN base
//   seqalloc run --policy rollout --policy-opt score=completion --policy-opt samples=4 ...
//
// A free robot (rear first) builds a sandbox from its Observation — the robots that
// decided earlier in this round already carry their actions; those later in the round are
// still deciding and the sandbox decides them with the base policy, i.e. robot i "estimates
// robots i+1..n with the base policy". For each of the base policy's top valid candidates it
// forces the candidate in a clone of the sandbox, runs `horizon` steps with every robot on
// the base policy and scores the accumulated reward (V(s^{t+m}) = 0), or runs to the end
// and scores the simulated completion time. Every candidate sees the same sampled worlds
// (common random numbers). The sandbox is built from the Observation only: unknown loads
// come from the priors, drawn from this run's sampling stream (RunContext::sampling_rng).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <seqalloc/host.hpp>
#include <seqalloc/policy.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "neighbourhood.hpp"

namespace seqalloc::rollout {
namespace {

// n - 1 helper threads that, with the caller, run job(0..n-1) of one decision and wait.
// A decision's work is ~0.1 ms and the kernel's work between two decisions a few µs, while
// waking a thread blocked on a condition variable costs tens of µs on a virtual machine: so
// both sides spin for up to kSpin before they block (a helper that found no work for that long
// sleeps until the next decision).
class Helpers {
public:
    explicit Helpers(int n) : errors_(static_cast<std::size_t>(n)) {
        for (int t = 1; t < n; ++t) threads_.emplace_back([this, t] { serve(t); });
    }
    Helpers(const Helpers&) = delete;
    Helpers& operator=(const Helpers&) = delete;
    ~Helpers() {
        {
            std::lock_guard lock(mu_);
            stop_.store(true, std::memory_order_release);
        }
        wake_.notify_all();
        for (auto& th : threads_) th.join();
    }
    int size() const noexcept { return static_cast<int>(threads_.size()) + 1; }

    // job(t) for every t, t = 0 on this thread; rethrows the first failure (by t).
    void run(const std::function<void(int)>& job) {
        job_ = &job;
        pending_.store(static_cast<int>(threads_.size()), std::memory_order_relaxed);
        {
            std::lock_guard lock(mu_);
            generation_.fetch_add(1, std::memory_order_release);
        }
        wake_.notify_all();
        attempt(job, 0);
        spin_until([this] { return pending_.load(std::memory_order_acquire) == 0; }, done_);
        for (auto& e : errors_)
            if (e) std::rethrow_exception(std::exchange(e, nullptr));
    }

private:
    static constexpr std::chrono::microseconds kSpin{200};

    // Spins until ready(), for at most kSpin, then waits on `cv` (notified under mu_).
    template <class Ready>
    void spin_until(const Ready& ready, std::condition_variable& cv) {
        const auto until = std::chrono::steady_clock::now() + kSpin;
        for (unsigned i = 1; !ready(); ++i) {
            if (i % 64 == 0 && std::chrono::steady_clock::now() > until) {
                std::unique_lock lock(mu_);
                cv.wait(lock, ready);
                return;
            }
        }
    }
    void attempt(const std::function<void(int)>& job, int t) {
        try {
            job(t);
        } catch (...) {
            errors_[static_cast<std::size_t>(t)] = std::current_exception();
        }
    }
    void serve(int t) {
        std::uint64_t seen = 0;
        for (;;) {
            spin_until(
                [&] {
                    return stop_.load(std::memory_order_acquire) ||
                           generation_.load(std::memory_order_acquire) != seen;
                },
                wake_);
            if (stop_.load(std::memory_order_acquire)) return;
            seen = generation_.load(std::memory_order_acquire);
            attempt(*job_, t);
            if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
                std::lock_guard lock(mu_);  // a caller between its check and its wait sees it
                done_.notify_all();
            }
        }
    }

    std::vector<std::thread> threads_;
    std::vector<std::exception_ptr> errors_;
    std::mutex mu_;
    std::condition_variable wake_, done_;
    const std::function<void(int)>* job_ = nullptr;  // published by generation_'s release
    std::atomic<std::uint64_t> generation_{0};
    std::atomic<int> pending_{0};
    std::atomic<bool> stop_{false};
};

enum class Score { reward, completion };
// V(s^{t+m}) of eq. (15): zero, or the value network's (value=FILE) or the base's.
enum class Terminal { zero, base };

class Rollout final : public Policy {
public:
    // Every option the rollout does not declare goes to its base policy, and is checked
    // against the base's declaration; `base.K=V` passes K even when the rollout uses K itself.
    static constexpr Option kOptions[] = {
        {.name = "base",
         .type = OptionType::text,
         .fallback = "greedy",
         .help = "the base policy (a name or a path to a .so; --base P)"},
        {.name = "preset",
         .type = OptionType::choice,
         .fallback = "paper",
         .choices = "paper|exact",
         .help = "paper: top 4 candidates, m = k steps, accumulated reward (§IV-B); exact: scored "
                 "by completion"},
        {.name = "candidates",
         .type = OptionType::integer,
         .fallback = "4",
         .lo = 1,
         .hi = 64,
         .help = "candidate actions compared per decision"},
        {.name = "horizon",
         .type = OptionType::real,
         .fallback = "0",
         .lo = 0,
         .hi = 1e12,
         .help = "lookahead steps m (0: k = l_wc / l_seg)"},
        {.name = "samples",
         .type = OptionType::integer,
         .fallback = "1",
         .lo = 1,
         .hi = 1000,
         .help = "sampled worlds per decision (common to every candidate)"},
        {.name = "score",
         .type = OptionType::choice,
         .choices = "reward|completion",
         .help = "reward: accumulated over the horizon; completion: simulated to the end (default "
                 "by preset)"},
        {.name = "gamma",
         .type = OptionType::real,
         .fallback = "1",
         .lo = 0,
         .hi = 1,
         .help = "per-step discount of the reward score",
         .flags = kOptionRun | kOptionLowOpen},
        {.name = "terminal",
         .type = OptionType::choice,
         .choices = "zero|base",
         .help = "V(s^{t+m}) added to the reward score: zero (the paper's simplest), or base: the "
                 "value of the decider's state at the horizon, from value=FILE or the base's own "
                 "(DQN: its max Q) (default base with value=FILE, else zero)"},
        {.name = "terminal_of",
         .type = OptionType::choice,
         .choices = "decider|all",
         .help = "with terminal=base: the value of the deciding robot, or the sum over all robots "
                 "(default decider; refused without a terminal value)"},
        {.name = "value",
         .type = OptionType::path,
         .help = "with terminal=base: the terminal value from this value network instead of the "
                 "base (seqalloc train --policy dqn --preset value; a greedy base has no value)"},
        {.name = "extend",
         .type = OptionType::boolean,
         .fallback = "1",
         .help = "also compare the actions the base does not propose"},
        {.name = "partition",
         .type = OptionType::choice,
         .fallback = "none",
         .choices = "none|groups",
         .help = "groups: each round's robots improve with probability p0, else follow the base, "
                 "in groups (Fig. 14; docs/rollout.md)"},
        {.name = "p0",
         .type = OptionType::real,
         .lo = 0,
         .hi = 1,
         .help = "with partition=groups: probability that a robot improves (default 0.5)"},
        {.name = "sandbox",
         .type = OptionType::choice,
         .choices = "full|local",
         .help = "full: the whole pipeline; local: the robots and segments the horizon can reach "
                 "(default local with partition=groups and score=reward, else full)"},
        {.name = "neighbours",
         .type = OptionType::integer,
         .lo = 0,
         .hi = 1000,
         .help = "sandbox=local: robots kept on each side of the decider, the nearest within the "
                 "horizon's reach (default or 0: max(4, moves in the horizon / k), 4 at m = k, 8 "
                 "at m = 32)"},
        {.name = "batch",
         .type = OptionType::boolean,
         .help = "1: advance a decision's trials side by side and rank the base's simultaneous "
                 "decisions in one rank_batch call (same results; slower with the DQN's cache, "
                 "docs/rollout.md; default 0)"},
        {.name = "failure_mtbf",
         .type = OptionType::real,
         .lo = 0,
         .hi = 1e9,
         .help = "time steps: the sandboxes expect every robot to fail after an exponential "
                 "lifetime of this mean (never repaired); 0 (default): they expect none"},
        {.name = "base.*",
         .type = OptionType::forward,
         .choices = "base",
         .help = "base.K=V: option K of the base"},
        {.name = "*",
         .type = OptionType::forward,
         .choices = "base",
         .help = "any other option goes to the base"},
    };

    explicit Rollout(const PolicyConfig& cfg) {
        const std::string preset = cfg.text("preset");
        // paper: top 4 candidates, m = k steps, one sample, accumulated reward, V = 0
        // (§IV-B, §IV-D).
        // exact: the same candidates scored by the simulated completion time (to the end).
        base_spec_ = cfg.text("base");
        candidates_ = cfg.integer("candidates");
        horizon_ = cfg.real("horizon");  // 0: k = l_wc / l_seg, set in begin_run
        samples_ = cfg.integer("samples");
        gamma_ = cfg.real("gamma");
        extend_ = cfg.boolean("extend");
        batch_ = cfg.get_bool("batch", false);  // no declared default: unset unless given
        score_ = cfg.get("score", preset == "exact" ? "completion" : "reward") == "completion"
                     ? Score::completion
                     : Score::reward;
        value_model_ = cfg.get("value", "");
        terminal_ = cfg.get("terminal", value_model_.empty() ? "zero" : "base") == "base"
                        ? Terminal::base
                        : Terminal::zero;
        all_robots_ = cfg.get("terminal_of", "decider") == "all";
        if (cfg.has("terminal_of") && terminal_ != Terminal::base)  // no value to take it of
            throw std::invalid_argument(
                "rollout: terminal_of needs a terminal value (terminal=base or value=FILE)");
        if (terminal_ == Terminal::base && score_ == Score::completion)
            throw std::invalid_argument(
                "rollout: terminal=base needs score=reward (a run to the end has no horizon)");
        if (!value_model_.empty() && terminal_ == Terminal::zero)
            throw std::invalid_argument("rollout: value=FILE needs terminal=base (or unset)");
        if (base_spec_ == "rollout")
            throw std::invalid_argument("rollout: base=rollout would recurse");
        groups_ = cfg.text("partition") == "groups";
        if (cfg.has("p0") && !groups_)
            throw std::invalid_argument("rollout: p0 needs partition=groups");
        p0_ = cfg.get_double("p0", 0.5);
        failure_mtbf_ = cfg.get_double("failure_mtbf", 0.0);
        if (failure_mtbf_ > 0 && score_ == Score::completion)
            // A trial that loses a task ends early and would score best.
            throw std::invalid_argument("rollout: failure_mtbf needs score=reward");
        local_ =
            cfg.get("sandbox", groups_ && score_ == Score::reward ? "local" : "full") == "local";
        if (cfg.has("neighbours") && !local_)
            throw std::invalid_argument("rollout: neighbours needs sandbox=local");
        hood_ = Neighbourhood(cfg.get_int("neighbours", 0));  // no declared default: 0, automatic
        if (local_ && score_ == Score::completion)
            throw std::invalid_argument(
                "rollout: sandbox=local needs score=reward (a neighbourhood is not run to the "
                "end)");
        for (const auto& [k, v] : cfg.values)
            if (!declared(k) && k.rfind("base.", 0) != 0) base_cfg_.values[k] = v;
        for (const auto& [k, v] : cfg.values)
            if (k.rfind("base.", 0) == 0 && k.size() > 5) {
                if (base_cfg_.has(k.substr(5)))  // K passed on and base.K: one would win
                    throw std::invalid_argument("rollout: " + k + " and " + k.substr(5) +
                                                " both set the base's " + k.substr(5) +
                                                "; give one");
                base_cfg_.values[k.substr(5)] = v;
            }
    }

    void begin_run(const RunContext& ctx) override {
        if (!ctx.host)
            throw std::runtime_error(
                "rollout: this runner offers no host (RunContext::host): no sandbox");
        if (!base_ || host_ != ctx.host) {
            base_ = ctx.host->create_policy(base_spec_, base_cfg_);
            value_known_ = false;
            extra_.clear();
            valuers_.clear();
            helpers_.reset();
        }
        host_ = ctx.host;
        // The base decides inside this policy and in its sandboxes: the run's rounds are not its
        // to partition (a rollout loaded as the base by path then refuses partition=groups).
        RunContext base_ctx = ctx;
        base_ctx.rounds = nullptr;
        base_->begin_run(base_ctx);
        // More threads (Host::threads) only for a base that offers rank_batch: it promises
        // answers that depend on the Observation alone, so its per-thread instances agree.
        const int threads = base_->rank_batch({}, {}) ? ctx.host->threads() : 1;
        while (static_cast<int>(extra_.size()) + 1 < threads)
            extra_.push_back(ctx.host->create_policy(base_spec_, base_cfg_));
        for (auto& b : extra_) b->begin_run(base_ctx);
        if (!value_model_.empty()) {  // one value network per thread, like the base
            while (static_cast<int>(valuers_.size()) < threads)
                valuers_.push_back(value_network(*ctx.host));
            for (auto& v : valuers_) v->begin_run(base_ctx);
        }
        if (threads > 1 && (!helpers_ || helpers_->size() != threads))
            helpers_ = std::make_unique<Helpers>(threads);
        threads_ = threads;
        rng_ = ctx.sampling_rng;
        steps_ =
            horizon_ > 0 ? horizon_ : static_cast<double>(ctx.scenario ? ctx.scenario->reach : 4);
        if (groups_) {
            if (!ctx.rounds)
                throw std::runtime_error(
                    "rollout: partition=groups needs a runner with decision rounds "
                    "(RunContext::rounds)");
            ctx.rounds->partition(p0_);
        }
    }

    void rank(const Observation& full, ActionList& out) override {
        if (groups_ && full.maintain) {  // the policy maintain group: the base's own ranking
            base_->rank(full, out);
            return;
        }
        proposals_.clear();
        base_->rank(full, proposals_);
        if (extend_) append_fill(full);
        const Observation& obs = local_ ? hood_.view(full, steps_) : full;

        // The first `candidates_` distinct actions the engine would accept, base order first.
        // Sample 0's world is `root`: a candidate's accepted probe is its sample-0 trial. A
        // refused force changes nothing (Simulation::force checks first), so the probe is reused.
        auto root = world_of(obs);
        decide_terminal(*root);
        self_ = obs.self;
        cands_.clear();
        boxes_.clear();  // the trials: root with each candidate forced first
        Sandbox* probe = nullptr;
        for (const Action& a : proposals_) {
            if (static_cast<int>(cands_.size()) == candidates_) break;
            if (std::find(cands_.begin(), cands_.end(), a) != cands_.end()) continue;
            if (!probe) probe = &trial(boxes_.size(), *root);
            if (probe->force(obs.self, a) != Rejection::none) continue;  // invalid: skip it
            cands_.push_back(a);
            boxes_.push_back(probe);
            probe = nullptr;
        }
        if (cands_.size() <= 1) {  // nothing to compare (the engine holds when the list is empty)
            out.insert(out.end(), cands_.begin(), cands_.end());
            return;
        }

        // Sample j's world (loads from the priors, drawn in sample order) is shared by every
        // candidate (CRN): candidate c of sample j is trial j * n_c + c.
        for (int j = 1; j < samples_; ++j) {
            const auto world = world_of(obs);
            for (const Action& a : cands_) {
                Sandbox& t = trial(boxes_.size(), *world);
                t.force(obs.self, a);
                boxes_.push_back(&t);
            }
        }
        evaluate_all();
        score_sum_.assign(cands_.size(), 0.0);
        for (std::size_t t = 0; t < boxes_.size(); ++t)
            score_sum_[t % cands_.size()] += scores_[t];  // samples summed in order
        order_.resize(cands_.size());
        for (std::size_t c = 0; c < order_.size(); ++c) order_[c] = c;
        // Best mean score first; ties keep the base policy's order.
        std::stable_sort(order_.begin(), order_.end(), [this](std::size_t a, std::size_t b) {
            return score_sum_[a] > score_sum_[b];
        });
        for (std::size_t c : order_) out.push_back(cands_[c]);
    }

private:
    static bool declared(const std::string& k) {
        for (const Option& o : kOptions)
            if (o.type != OptionType::forward && k == o.name) return true;
        return false;
    }

    // Trial i of this decision: a copy of `from` in the i-th kept sandbox (its storage reused:
    // no allocation once a decision of this size has been seen).
    Sandbox& trial(std::size_t i, const Sandbox& from) {
        if (i < pool_.size()) {
            pool_[i]->assign(from);
        } else {
            pool_.push_back(from.clone());
        }
        return *pool_[i];
    }

    // scores_[t] = the score of boxes_[t]. With threads (a base that offers rank_batch) the
    // trials are split into contiguous shares, thread t ranking with base instance t; the
    // scores depend neither on the split nor on batch_.
    void evaluate_all() {
        const std::size_t n = boxes_.size();
        scores_.assign(n, 0.0);
        if (threads_ <= 1 || n < 2) {
            evaluate_share(*base_, valuer(0), 0, n);
            return;
        }
        const auto parts = static_cast<std::size_t>(threads_);
        helpers_->run([&](int t) {
            const auto ut = static_cast<std::size_t>(t);
            const std::size_t from = n * ut / parts, to = n * (ut + 1) / parts;
            if (from < to) evaluate_share(t == 0 ? *base_ : *extra_[ut - 1], valuer(t), from, to);
        });
    }

    // Trials [from, to): one after the other, or with batch=1 side by side (Host::advance_all:
    // the base's simultaneous decisions ranked in one rank_batch call).
    void evaluate_share(Policy& base, Policy& value, std::size_t from, std::size_t to) {
        if (!batch_ || (score_ == Score::reward && gamma_ != 1.0)) {
            for (std::size_t t = from; t < to; ++t) scores_[t] = evaluate(base, value, *boxes_[t]);
            return;
        }
        host_->advance_all(std::span<Sandbox* const>(boxes_).subspan(from, to - from), base,
                           score_ == Score::completion ? 1e12 : steps_,
                           std::span<double>(scores_).subspan(from, to - from));
        if (score_ == Score::completion)
            for (std::size_t t = from; t < to; ++t) scores_[t] = completion_score(*boxes_[t]);
        else
            for (std::size_t t = from; t < to; ++t) scores_[t] += terminal_value(value, *boxes_[t]);
    }

    // The value network of value=FILE (a dqn model made with preset=value).
    PolicyPtr value_network(const Host& host) const {
        try {
            return host.create_policy("dqn", {{{"model", value_model_}}});
        } catch (const std::exception& e) {
            throw PolicyError("rollout: value = " + value_model_ + ": " + e.what());
        }
    }

    // Whose value() thread t's terminal values come from: the value network, else the base.
    Policy& valuer(int t) const {
        if (!valuers_.empty()) return *valuers_[static_cast<std::size_t>(t)];
        return t == 0 ? *base_ : *extra_[static_cast<std::size_t>(t) - 1];
    }

    // V(s^{t+m}): the base's value of the sandbox's state at the horizon (0 when unused),
    // discounted like the reward's last step.
    double terminal_value(Policy& valuer, Sandbox& box) const {
        if (!use_value_) return 0;
        double v = 0;
        if (!box.value(valuer, all_robots_ ? -1 : self_, v))
            throw std::runtime_error("rollout: the base stopped giving a value (terminal=base)");
        return std::pow(gamma_, steps_) * v;
    }

    // A sampled world (the priors' loads from the sampling stream) and, with failure_mtbf, the
    // robots' lifetimes from the same stream, shared by every candidate's trial (CRN).
    std::unique_ptr<Sandbox> world_of(const Observation& obs) {
        auto world = host_->make_sandbox(obs, rng_);
        if (failure_mtbf_ > 0 && !world->assume_failures(failure_mtbf_, rng_))
            throw std::runtime_error(
                "rollout: failure_mtbf: this host's sandboxes have no failures");
        return world;
    }

    // Whether this run adds the base's terminal value: asked of the base once, on the first
    // decision's root sandbox (on this thread, before any trial).
    void decide_terminal(Sandbox& root) {
        if (value_known_) return;
        value_known_ = true;
        double v = 0;
        const bool has = terminal_ == Terminal::base && root.value(valuer(0), -1, v);
        if (terminal_ == Terminal::base && !has)
            throw std::runtime_error(
                "rollout: terminal=base, but the base '" + base_spec_ +
                "' has no value (Policy::value: the dqn policy has one; or give value=FILE)");
        use_value_ = has;
    }

    // The completion score of a sandbox run to the end: minus its completion time.
    static double completion_score(const Sandbox& box) {
        return box.ended() ? -box.now_steps() : -std::numeric_limits<double>::infinity();
    }

    double evaluate(Policy& base, Policy& value, Sandbox& box) const {
        if (score_ == Score::completion) {
            box.advance(base, 1e12);
            return completion_score(box);
        }
        if (gamma_ == 1.0) {
            const double reward = box.advance(base, steps_);  // first: the value is at the horizon
            return reward + terminal_value(value, box);
        }
        // Discounted per time step: sum_j gamma^j r_{t+j}.
        double total = 0, w = 1;
        for (double done = 0; done < steps_ && !box.ended(); done += 1.0, w *= gamma_)
            total += w * box.advance(base, std::min(1.0, steps_ - done));
        return total + terminal_value(value, box);
    }

    // Candidates beyond the base policy's own list (greedy proposes a single action):
    // free tasks within reach, nearest first, then moves without a task, farthest first,
    // then holding. The base's actions stay first, so the base's choice is always a candidate.
    void append_fill(const Observation& obs) {
        const int p = obs.position();
        for (int s : obs.free_tasks_within_reach()) proposals_.push_back({s - p, true});
        for (int s = obs.last_in_reach(); s > p; --s) proposals_.push_back({s - p, false});
        proposals_.push_back({0, false});
    }

    std::string base_spec_;
    PolicyConfig base_cfg_;
    int candidates_ = 4;
    double horizon_ = 0;
    int samples_ = 1;
    double gamma_ = 1.0;
    bool extend_ = true;
    bool batch_ = false;
    Score score_ = Score::reward;
    Terminal terminal_ = Terminal::zero;
    bool use_value_ = false;    // the scores add the base's terminal value
    bool value_known_ = false;  // use_value_ decided (on the first decision with candidates)
    int self_ = 0;              // the decider, whose terminal value counts
    bool all_robots_ = false;   // terminal_of=all
    bool groups_ = false;       // partition=groups
    double p0_ = 0.5;
    double failure_mtbf_ = 0;  // failure_mtbf: the failures the sandboxes expect (0: none)
    bool local_ = false;       // sandbox=local
    Neighbourhood hood_;

    const Host* host_ = nullptr;
    PolicyPtr base_;
    std::vector<PolicyPtr> extra_;    // base instances of the helper threads
    std::string value_model_;         // value=FILE
    std::vector<PolicyPtr> valuers_;  // its networks, one per thread
    std::unique_ptr<Helpers> helpers_;
    int threads_ = 1;
    Rng rng_;
    double steps_ = 4;
    ActionList proposals_, cands_;
    std::vector<double> score_sum_, scores_;
    std::vector<std::unique_ptr<Sandbox>> pool_;  // the trials' sandboxes, kept across decisions
    std::vector<Sandbox*> boxes_;                 // this decision's trials (in pool_)
    std::vector<std::size_t> order_;
};

}  // namespace
}  // namespace seqalloc::rollout

SEQALLOC_POLICY_PLUGIN(seqalloc::rollout::Rollout, "rollout", "1.0.0")
