// core/kernel/decision_rounds.cpp — ideal decision rounds (information simply arrives, §IV-A) and
// the deep-copying holder of a Simulation's rounds.
#include "core/kernel/decision_rounds.hpp"

#include <algorithm>
#include <vector>

#include "events/comm/comm_graph.hpp"

namespace seqalloc {

std::unique_ptr<DecisionRounds> IdealRounds::clone() const {
    return std::make_unique<IdealRounds>(*this);
}

void IdealRounds::start_round(RoundKernel k, Policy& policy, EventObserver* observer) {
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
        return true;
    }
    return false;
}

void IdealRounds::decide_pending(RoundKernel k, Policy& policy, EventObserver* observer) {
    earlier_.push_back(k.decide(deciders_[next_], obs_, policy, observer));
    ++next_;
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
