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
// come from the priors, drawn from this run's Purpose::rollout stream.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <seqalloc/host.hpp>
#include <seqalloc/policy.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace seqalloc::rollout {
namespace {

enum class Score { reward, completion };

// Keys the rollout consumes; every other option goes to the base policy.
constexpr const char* kOwnKeys[] = {"base", "candidates", "horizon", "samples", "score", "gamma", "preset", "extend"};

bool own_key(const std::string& k) {
    for (const char* o : kOwnKeys)
        if (k == o) return true;
    return false;
}

class Rollout final : public Policy {
public:
    explicit Rollout(const PolicyConfig& cfg) {
        const std::string preset = cfg.get("preset", "paper");
        if (preset != "paper" && preset != "exact")
            throw std::invalid_argument("rollout: preset '" + preset + "': known presets are paper, exact");
        // paper: top 4 candidates, m = k steps, one sample, accumulated reward, V = 0 (§IV-B, §IV-D).
        // exact: the same candidates scored by the simulated completion time (to the end).
        base_spec_ = cfg.get("base", "greedy");
        candidates_ = cfg.get_int("candidates", 4);
        horizon_ = cfg.get_double("horizon", 0.0);  // 0: k = l_wc / l_seg, set in begin_run
        samples_ = cfg.get_int("samples", 1);
        gamma_ = cfg.get_double("gamma", 1.0);
        extend_ = cfg.get_int("extend", 1) != 0;
        const std::string score = cfg.get("score", preset == "exact" ? "completion" : "reward");
        if (score == "reward")
            score_ = Score::reward;
        else if (score == "completion")
            score_ = Score::completion;
        else
            throw std::invalid_argument("rollout: score '" + score + "': use reward or completion");
        if (candidates_ < 1 || candidates_ > 64) throw std::invalid_argument("rollout: candidates must be in 1..64");
        if (samples_ < 1 || samples_ > 1000) throw std::invalid_argument("rollout: samples must be in 1..1000");
        if (horizon_ < 0) throw std::invalid_argument("rollout: horizon must be >= 0 (0 = k)");
        if (!(gamma_ > 0 && gamma_ <= 1)) throw std::invalid_argument("rollout: gamma must be in (0, 1]");
        if (base_spec_ == "rollout") throw std::invalid_argument("rollout: base=rollout would recurse");
        // Other keys go to the base; `base.K=V` passes K even when the rollout uses K itself.
        for (const auto& [k, v] : cfg.values)
            if (!own_key(k) && k.rfind("base.", 0) != 0) base_cfg_.values[k] = v;
        for (const auto& [k, v] : cfg.values)
            if (k.rfind("base.", 0) == 0 && k.size() > 5) base_cfg_.values[k.substr(5)] = v;
    }

    void begin_run(const RunContext& ctx) override {
        if (!ctx.host) throw std::runtime_error("rollout: this runner offers no host (RunContext::host): no sandbox");
        if (!base_ || host_ != ctx.host) base_ = ctx.host->create_policy(base_spec_, base_cfg_);
        host_ = ctx.host;
        base_->begin_run(ctx);
        rng_ = Rng::stream(ctx.seed, ctx.run_number, Purpose::rollout);
        steps_ = horizon_ > 0 ? horizon_ : static_cast<double>(ctx.scenario ? ctx.scenario->reach : 4);
    }

    void rank(const Observation& obs, ActionList& out) override {
        proposals_.clear();
        base_->rank(obs, proposals_);
        if (extend_) append_fill(obs);

        // The first `candidates_` distinct actions the engine would accept, base order first.
        // Sample 0's world is `root`: a candidate's accepted probe is its sample-0 trial. A
        // refused force changes nothing (Simulation::force checks first), so the probe is reused.
        auto root = host_->make_sandbox(obs, rng_);
        cands_.clear();
        std::vector<std::unique_ptr<Sandbox>> first_trials;  // root with each candidate forced
        std::unique_ptr<Sandbox> probe;
        for (const Action& a : proposals_) {
            if (static_cast<int>(cands_.size()) == candidates_) break;
            if (std::find(cands_.begin(), cands_.end(), a) != cands_.end()) continue;
            if (!probe) probe = root->clone();
            if (probe->force(obs.self, a) != Rejection::none) continue;  // invalid: skip it
            cands_.push_back(a);
            first_trials.push_back(std::move(probe));
        }
        if (cands_.size() <= 1) {  // nothing to compare (the engine holds when the list is empty)
            out.insert(out.end(), cands_.begin(), cands_.end());
            return;
        }

        score_sum_.assign(cands_.size(), 0.0);
        for (std::size_t c = 0; c < cands_.size(); ++c) score_sum_[c] += evaluate(*first_trials[c]);
        for (int j = 1; j < samples_; ++j) {
            // Sample j: one world (loads from the priors) shared by every candidate (CRN).
            const auto world = host_->make_sandbox(obs, rng_);
            for (std::size_t c = 0; c < cands_.size(); ++c) {
                auto trial = world->clone();
                trial->force(obs.self, cands_[c]);
                score_sum_[c] += evaluate(*trial);
            }
        }
        order_.resize(cands_.size());
        for (std::size_t c = 0; c < order_.size(); ++c) order_[c] = c;
        // Best mean score first; ties keep the base policy's order.
        std::stable_sort(order_.begin(), order_.end(),
                         [this](std::size_t a, std::size_t b) { return score_sum_[a] > score_sum_[b]; });
        for (std::size_t c : order_) out.push_back(cands_[c]);
    }

private:
    double evaluate(Sandbox& box) {
        if (score_ == Score::completion) {
            box.advance(*base_, 1e12);
            return box.ended() ? -box.now_steps() : -std::numeric_limits<double>::infinity();
        }
        if (gamma_ == 1.0) return box.advance(*base_, steps_);
        // Discounted per time step: sum_j gamma^j r_{t+j}.
        double total = 0, w = 1;
        for (double done = 0; done < steps_ && !box.ended(); done += 1.0, w *= gamma_)
            total += w * box.advance(*base_, std::min(1.0, steps_ - done));
        return total;
    }

    // Candidates beyond the base policy's own list (greedy proposes a single action):
    // free tasks within reach, nearest first, then moves without a task, farthest first,
    // then holding. The base's actions stay first, so the base's choice is always a candidate.
    void append_fill(const Observation& obs) {
        const int p = obs.position();
        const int last = std::min(p + obs.reach(), obs.segments());
        for (int s = std::max(p, 1); s <= last; ++s)
            if (obs.status(s) == TaskStatus::free) proposals_.push_back({s - p, true});
        for (int s = last; s > p; --s) proposals_.push_back({s - p, false});
        proposals_.push_back({0, false});
    }

    std::string base_spec_;
    PolicyConfig base_cfg_;
    int candidates_ = 4;
    double horizon_ = 0;
    int samples_ = 1;
    double gamma_ = 1.0;
    bool extend_ = true;
    Score score_ = Score::reward;

    const Host* host_ = nullptr;
    HostedPolicy base_{nullptr, nullptr};
    Rng rng_;
    double steps_ = 4;
    ActionList proposals_, cands_;
    std::vector<double> score_sum_;
    std::vector<std::size_t> order_;
};

}  // namespace
}  // namespace seqalloc::rollout

SEQALLOC_POLICY_PLUGIN(seqalloc::rollout::Rollout, "rollout", "1.0.0")
