// plugins/dqn — the DQN policy of §IV-A/§IV-C/§IV-D and its offline trainer (docs/dqn.md).
//
//   seqalloc train --policy dqn --scenario scenarios/case1.ini --out case1.dqn
//   seqalloc run   --policy dqn --model case1.dqn --scenario scenarios/case1.ini --robots 7
//
// This file is the policy and the plugin's entry; the trainer is train.cpp.
//
// Execution: each free robot, rear first, encodes its Fig. 7 state, evaluates the
// network once and proposes all 2(k+1) actions by decreasing Q (the order of the
// softmax pi(a|s) of eq. 11). The engine takes the first valid one, so a task already
// claimed earlier in the round is skipped for the next action on the list.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "dqn_policy.hpp"
#include "train.hpp"

namespace seqalloc::dqn {
namespace {

// Network evaluations by every DqnPolicy of the process (states not found in a cache), read by
// bench/bench_rollout through seqalloc_dqn_forward_passes().
std::atomic<std::uint64_t> g_forward_passes{0};

}  // namespace

DqnPolicy::DqnPolicy(const PolicyConfig& cfg) {
    if (!cfg.has("model"))
        throw std::invalid_argument(
            "the dqn policy needs a model: --model FILE (train one with seqalloc train "
            "--policy dqn)");
    model_ = load_model(cfg.get("model"));
    what_ = "model " + cfg.get("model");
    epsilon_ = cfg.real("epsilon");
    setup();
}

DqnPolicy::DqnPolicy(Model m, double epsilon)
    : model_(std::move(m)), what_("model"), epsilon_(epsilon) {
    setup();
}

void DqnPolicy::begin_run(const RunContext& ctx) {
    // A model for another k is the user's input that does not fit: exit 2, not 1.
    if (ctx.scenario && ctx.scenario->reach != enc_.k())
        throw PolicyError(what_ + " was trained for k = l_wc/l_seg = " + std::to_string(enc_.k()) +
                          ", this scenario has k = " + std::to_string(ctx.scenario->reach));
    rng_ = ctx.rng;
}

void DqnPolicy::rank(const Observation& obs, ActionList& out) {
    if (model_.is_value()) throw std::runtime_error(value_only());
    enc_.encode(obs, x_.data());
    const float* q = lookup(x_.data());
    const int n = model_.net.outputs();
    if (epsilon_ > 0 && rng_.uniform() < epsilon_) {
        // Exploration (training only): a uniformly random order.
        std::iota(order_.begin(), order_.begin() + n, 0);
        for (int i = n - 1; i > 0; --i)
            std::swap(order_[static_cast<std::size_t>(i)],
                      order_[rng_.below(static_cast<std::uint64_t>(i) + 1)]);
    } else {
        std::copy_n(cache_.order(q), n, order_.begin());  // by decreasing q
    }
    propose(obs, n, out);
}

// Without exploration rank() is a function of the Observation: the states of many
// sandboxes are encoded together, those not remembered evaluated in one forward_many.
bool DqnPolicy::rank_batch(std::span<const Observation* const> obs, std::span<ActionList> out) {
    if (epsilon_ > 0) return false;  // draws from the run's rng: rank one by one
    if (model_.is_value()) {
        if (obs.empty()) return true;
        throw std::runtime_error(value_only());
    }
    const auto B = static_cast<Eigen::Index>(obs.size());
    const int in = enc_.size();
    xs_.resize(in, B);
    qs_.resize(obs.size());
    misses_.clear();
    cache_.room_for(obs.size());
    for (Eigen::Index i = 0; i < B; ++i) {
        float* x = xs_.col(i).data();
        enc_.encode(*obs[static_cast<std::size_t>(i)], x);
        qs_[static_cast<std::size_t>(i)] = cache_.find(x, QCache::hash(x, in));
        if (!qs_[static_cast<std::size_t>(i)]) misses_.push_back(i);
    }
    if (!misses_.empty()) {
        miss_x_.resize(in, static_cast<Eigen::Index>(misses_.size()));
        for (std::size_t m = 0; m < misses_.size(); ++m)
            miss_x_.col(static_cast<Eigen::Index>(m)) = xs_.col(misses_[m]);
        const Mat& q = model_.net.forward_many(miss_x_);
        g_forward_passes.fetch_add(misses_.size(), std::memory_order_relaxed);
        for (std::size_t m = 0; m < misses_.size(); ++m) {
            const float* x = xs_.col(misses_[m]).data();
            const std::uint64_t h = QCache::hash(x, in);
            const float* known = cache_.find(x, h);  // the same state twice in this batch
            if (!known) known = remember(x, h, q.col(static_cast<Eigen::Index>(m)).data());
            qs_[static_cast<std::size_t>(misses_[m])] = known;
        }
    }
    const int n = model_.net.outputs();
    for (std::size_t i = 0; i < obs.size(); ++i) {
        std::copy_n(cache_.order(qs_[i]), n, order_.begin());
        propose(*obs[i], n, out[i]);
    }
    return true;
}

// The rollout's terminal value (docs/rollout.md): the network's max Q of the observed
// robot's state, in the reward's units (Q is trained on rewards times reward_scale).
bool DqnPolicy::value(const Observation& obs, double& v) {
    if (!(reward_scale_ != 0 && std::isfinite(reward_scale_))) return false;  // no units
    enc_.encode(obs, x_.data());
    const float* q = lookup(x_.data());
    v = *std::max_element(q, q + model_.net.outputs()) / reward_scale_;
    return true;
}

std::string DqnPolicy::value_only() const {
    return what_ +
           " is a value network (preset=value): it ranks no actions; give it to the "
           "rollout as value=FILE";
}

void DqnPolicy::setup() {
    enc_ = Fig7Encoder(model_.k(), model_.load_scale());
    reward_scale_ = model_.reward_scale();
    x_ = Vec::Zero(enc_.size());
    if (model_.net.outputs() > static_cast<int>(order_.size()))
        throw std::invalid_argument(what_ + ": too many actions");
    cache_ = QCache(enc_.size(), model_.net.outputs());
}

// The network's outputs for input x: remembered, or evaluated and remembered.
const float* DqnPolicy::lookup(const float* x) {
    const std::uint64_t h = QCache::hash(x, enc_.size());
    if (const float* q = cache_.find(x, h)) return q;
    cache_.room_for(1);
    const Vec& q = model_.net.forward1(Eigen::Map<const Vec>(x, enc_.size()));
    g_forward_passes.fetch_add(1, std::memory_order_relaxed);
    return remember(x, h, q.data());
}

// Stores input x's outputs q and their ranking (decreasing q, ties in index order).
const float* DqnPolicy::remember(const float* x, std::uint64_t h, const float* q) {
    const int n = model_.net.outputs();
    float* slot = cache_.insert(x, h);
    std::copy_n(q, n, slot);
    std::iota(order_.begin(), order_.begin() + n, 0);
    sort_by(slot, n);
    std::uint8_t* order = cache_.order(slot);
    for (int i = 0; i < n; ++i)
        order[i] = static_cast<std::uint8_t>(order_[static_cast<std::size_t>(i)]);
    return slot;
}

// order_[0..n) by decreasing q, ties in index order: a stable insertion sort (the order
// std::stable_sort gives, without its buffer: n = 2(k+1) is small).
void DqnPolicy::sort_by(const float* q, int n) noexcept {
    for (int i = 1; i < n; ++i) {
        const int v = order_[static_cast<std::size_t>(i)];
        int j = i;
        for (; j > 0 && q[v] > q[order_[static_cast<std::size_t>(j - 1)]]; --j)
            order_[static_cast<std::size_t>(j)] = order_[static_cast<std::size_t>(j - 1)];
        order_[static_cast<std::size_t>(j)] = v;
    }
}

// The actions in order_[0..n), as the engine should try them.
void DqnPolicy::propose(const Observation& obs, int n, ActionList& out) const {
    // End of the pipeline (docs/dqn.md): a move past the last segment stops at the last
    // segment, so "go forward" keeps its meaning where fewer than k segments remain.
    const int room = obs.segments() - obs.position();
    for (int i = 0; i < n; ++i) {
        Action a = Action::from_index(order_[static_cast<std::size_t>(i)]);
        if (a.forward > room) a.forward = room;
        // (0, 0) "stay without a task" is not an action of its own in §IV-C (relaying is
        // implied by connectivity); when nothing else is valid the engine holds anyway.
        if (a.forward == 0 && !a.take_task) continue;
        if (std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
    }
}

}  // namespace seqalloc::dqn

SEQALLOC_POLICY_PLUGIN_WITH_TRAINER(seqalloc::dqn::DqnPolicy, "dqn", "1.0.0",
                                    seqalloc::dqn::trainer())

// Network evaluations so far in this process (benchmarks: forward passes per decision).
extern "C" __attribute__((visibility("default"))) std::uint64_t seqalloc_dqn_forward_passes(void) {
    return seqalloc::dqn::g_forward_passes.load(std::memory_order_relaxed);
}
