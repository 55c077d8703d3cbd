// core/kernel/next_decision.cpp — the stepping protocol of DecisionRounds, for every driver.
#include "core/kernel/next_decision.hpp"

#include "core/kernel/decision_rounds.hpp"

namespace seqalloc {

namespace {
// What advance() is given while stepping: the rounds never ask it for a live decision (they
// pause first); under a protocol without an estimator it is asked for the action of a robot
// that did not arrive and has no guess (a hold in place). Stateless, so one serves every
// thread, and it outlives the rounds that keep a pointer to it between advance() and the next
// find_pending().
class NoGuess final : public Policy {
public:
    void rank(const Observation&, ActionList&) override {}
};

Policy& no_guess() {
    static NoGuess p;
    return p;
}
}  // namespace

void NextDecision::begin() noexcept {
    sim_.rounds().set_stepping(true);
}

void NextDecision::end() noexcept {
    sim_.rounds().set_stepping(false);
}

bool NextDecision::reach(Tick until, EventObserver* observer) {
    const DecisionRounds& rounds = sim_.rounds();
    while (!rounds.pending() && !sim_.ended()) {
        sim_.advance(no_guess(), until, observer);
        if (sim_.now() >= until) break;  // nothing more up to `until`
    }
    return pending();
}

bool NextDecision::pending() const noexcept {
    return sim_.rounds().pending() && !sim_.ended();
}

int NextDecision::robot() const noexcept {
    return sim_.ended() ? -1 : sim_.rounds().pending_robot();
}

const Observation& NextDecision::observation() const noexcept {
    return sim_.rounds().observation();
}

void NextDecision::decide(Policy& policy, EventObserver* observer) {
    DecisionRounds& rounds = sim_.rounds();
    rounds.decide_pending(RoundKernel(sim_), policy, observer);
    rounds.find_pending(RoundKernel(sim_));  // the next robot of the same round, if any
}

}  // namespace seqalloc
