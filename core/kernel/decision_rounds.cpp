// core/kernel/decision_rounds.cpp — ideal decision rounds (information simply arrives, §IV-A) and
// the deep-copying holder of a Simulation's rounds.
#include "core/kernel/decision_rounds.hpp"

#include <algorithm>
#include <vector>

#include "events/comm/comm_graph.hpp"

namespace seqalloc {

namespace {

// Every robot free at this tick decides now, one after the other, on the true state and
// the actions already chosen in the round.
class IdealRounds final : public DecisionRounds {
public:
    std::unique_ptr<DecisionRounds> clone() const override {
        return std::make_unique<IdealRounds>(*this);
    }

    void start_round(RoundKernel k, Policy& policy, EventObserver* observer) override {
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
        Observation obs;
        obs.scenario = &k.info();
        obs.now = k.now();
        obs.robots = robots;
        obs.tasks = k.tasks();
        for (int r : deciders_) {
            // A robot that became finished or busy earlier in this round no longer decides.
            if (robots[static_cast<std::size_t>(r)].activity != Activity::deciding) continue;
            obs.self = r;
            obs.earlier = earlier_;
            obs.round_index = static_cast<int>(earlier_.size());
            earlier_.push_back(k.decide(r, obs, policy, observer));
        }
    }

    void on_message(RoundKernel, const Event&) override {}  // ideal rounds send none
    void on_timer(RoundKernel, Policy&, EventObserver*) override {}
    void finish(CommStats&) const override {}

private:
    // Scratch reused across rounds (no allocation in the steady state).
    std::vector<int> deciders_;
    std::vector<Action> earlier_;
};

}  // namespace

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
