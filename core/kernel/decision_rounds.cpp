// core/kernel/decision_rounds.cpp — ideal decision rounds (information simply arrives, §IV-A) and
// the deep-copying holder of a Simulation's rounds.
#include "core/kernel/decision_rounds.hpp"

#include <algorithm>
#include <utility>
#include <vector>

#include "core/world/comm/comm_graph.hpp"

namespace seqalloc {

std::unique_ptr<DecisionRounds> IdealRounds::clone() const {
    return std::make_unique<IdealRounds>(*this);
}

void IdealRounds::start_round(RoundKernel k, Policy& policy, EventObserver* observer) {
    if (asked_) partition_ = *std::exchange(asked_, std::nullopt);
    const std::span<const RobotView> robots = k.robots();
    // Every robot deciding now became free since the last round (an ideal round decides
    // for all of them): no scan of the robots.
    deciders_.clear();
    for (int r : k.fresh_deciders())
        if (robots[static_cast<std::size_t>(r)].activity == Activity::deciding)
            deciders_.push_back(r);
    if (deciders_.empty()) return;
    k.count_round();
    comm::sort_rear_to_front(
        deciders_, [robots](int r) { return robots[static_cast<std::size_t>(r)].position; });
    deciders_.erase(std::unique(deciders_.begin(), deciders_.end()), deciders_.end());
    earlier_.clear();
    next_ = 0;
    if (partition_.on) {
        partition_.draw(deciders_.size(), group_, maintain_);
        decided_.clear();
        hidden_ = 0;
        hidden_count_ = 0;
    }
    if (stepping_) {
        if (find_pending(k)) k.pause();
        return;
    }
    while (find_pending(k)) decide_pending(k, policy, observer);
}

bool IdealRounds::find_pending(RoundKernel k) {
    const std::span<const RobotView> robots = k.robots();
    for (; next_ < deciders_.size(); ++next_) {
        const int r = deciders_[next_];
        // A robot that became finished or busy earlier in this round no longer decides.
        if (robots[static_cast<std::size_t>(r)].activity != Activity::deciding) continue;
        obs_.scenario = &k.info();
        obs_.now = k.now();
        obs_.robots = robots;
        obs_.tasks = k.tasks();
        obs_.self = r;
        obs_.earlier = earlier_;
        obs_.round_index = static_cast<int>(earlier_.size());
        obs_.group = -1;
        obs_.maintain = false;
        if (partition_.on) partitioned_view(k);
        return true;
    }
    return false;
}

void IdealRounds::decide_pending(RoundKernel k, Policy& policy, EventObserver* observer) {
    const int r = deciders_[next_];
    if (partition_.on)  // as it is before its decision; hidden unless it takes a task
        decided_.push_back(
            {r, group_[next_], !maintain_[next_], k.robots()[static_cast<std::size_t>(r)]});
    earlier_.push_back(k.decide(r, obs_, policy, observer));
    if (partition_.on && earlier_.back().take_task) decided_.back().hidden = false;
    ++next_;
}

// The pending decider's view: the true state, with the improving robots of earlier groups
// (deciding at the same time as its group, so unknown to it) as they were when the round
// began, and without their actions — unless they took a task: the task status is global
// information (§V-B 2: "robots still need the global task information to ensure that a task
// will not be allocated to multiple robots"), and a robot that took a task is on its way to
// it. Decisions of its own group and of every maintaining robot stay (the base policy is
// known to all).
void IdealRounds::partitioned_view(RoundKernel k) {
    obs_.group = group_[next_];
    obs_.maintain = maintain_[next_] != 0;
    for (; hidden_ < decided_.size() && decided_[hidden_].group < obs_.group; ++hidden_)
        hidden_count_ += decided_[hidden_].hidden ? 1 : 0;
    if (hidden_count_ == 0) return;  // nothing hidden: the true state, every action
    view_robots_.assign(k.robots().begin(), k.robots().end());
    view_earlier_.clear();
    for (std::size_t j = 0; j < decided_.size(); ++j) {
        const Decided& d = decided_[j];
        if (j < hidden_ && d.hidden)
            view_robots_[static_cast<std::size_t>(d.robot)] = d.before;
        else
            view_earlier_.push_back(earlier_[j]);
    }
    obs_.robots = view_robots_;
    obs_.earlier = view_earlier_;
    obs_.round_index = static_cast<int>(view_earlier_.size());
}

void Partition::draw(std::size_t deciders, std::vector<int>& group,
                     std::vector<std::uint8_t>& maintain) {
    group.resize(deciders);
    maintain.resize(deciders);
    int g = 0;
    for (std::size_t i = 0; i < deciders; ++i) {
        maintain[i] = rng.bernoulli(p0) ? 0 : 1;
        if (i > 0 && maintain[i]) ++g;
        group[i] = g;
    }
}

std::unique_ptr<DecisionRounds> ideal_rounds() {
    return std::make_unique<IdealRounds>();
}

std::unique_ptr<DecisionRounds> make_rounds(const comm::CommConfig& config, RoundKernel k,
                                            std::uint64_t seed, std::uint64_t run,
                                            Policy* estimator,
                                            std::unique_ptr<DecisionRounds> previous) {
    if (config.mode != comm::CommMode::ideal)
        return protocol_rounds(config, k, seed, run, estimator);
    // Ideal rounds keep nothing from one round to the next but their scratch.
    if (dynamic_cast<IdealRounds*>(previous.get())) return previous;
    return ideal_rounds();
}

Simulation::Rounds::Rounds() noexcept = default;
Simulation::Rounds::Rounds(const Rounds& other) : p_(other.p_ ? other.p_->clone() : nullptr) {}
Simulation::Rounds& Simulation::Rounds::operator=(const Rounds& other) {
    if (this != &other) p_ = other.p_ ? other.p_->clone() : nullptr;
    return *this;
}
Simulation::Rounds::Rounds(Rounds&&) noexcept = default;
Simulation::Rounds& Simulation::Rounds::operator=(Rounds&&) noexcept = default;
Simulation::Rounds::~Rounds() = default;
Simulation::Rounds& Simulation::Rounds::operator=(std::unique_ptr<DecisionRounds> r) noexcept {
    p_ = std::move(r);
    return *this;
}
std::unique_ptr<DecisionRounds> Simulation::Rounds::take() noexcept {
    return std::move(p_);
}

}  // namespace seqalloc
