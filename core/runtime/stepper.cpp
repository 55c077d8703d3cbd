#include "core/runtime/stepper.hpp"

#include <algorithm>
#include <stdexcept>

#include "core/kernel/task_field.hpp"
#include "core/runtime/given_policy.hpp"
#include "core/runtime/run_setup.hpp"

namespace seqalloc {

Stepper::Stepper(const ScenarioDef& def, Policy* estimator)
    : def_(def), estimator_(estimator), sim_(def.info()) {
    rewards_.assign(static_cast<std::size_t>(def.model.robots), 0.0);
}

void Stepper::reset(std::uint64_t seed, std::uint64_t run) {
    const ScenarioInfo info = def_.info();
    TaskField field;
    field.generate(info, seed, run);
    sim_.start(field,
               run_setup(def_, run, {.seed = seed, .host = &host_, .estimator = estimator_}));
    next_.begin();
    std::fill(rewards_.begin(), rewards_.end(), 0.0);
    started_ = true;
    next_.reach(NextDecision::kForever, this);
}

int Stepper::agent() const noexcept {
    return started_ ? next_.robot() : -1;
}

const Observation& Stepper::observation() const {
    if (agent() < 0) throw std::logic_error("Stepper: no decision pending (the run ended)");
    return next_.observation();
}

Rejection Stepper::check(const Action& a) const {
    return sim_.check(agent(), a);
}

void Stepper::mask(std::span<std::int8_t> out) const {
    const int r = agent();
    for (std::size_t i = 0; i < out.size(); ++i)
        out[i] = r >= 0 && i < static_cast<std::size_t>(actions()) &&
                         sim_.check(r, Action::from_index(static_cast<int>(i))) == Rejection::none
                     ? 1
                     : 0;
}

Rejection Stepper::step(const Action& a) {
    const int r = agent();
    if (r < 0) throw std::logic_error("Stepper: step() after the run ended");
    const Rejection why = sim_.check(r, a);
    std::fill(rewards_.begin(), rewards_.end(), 0.0);
    GivenPolicy given(a);
    next_.decide(given, this);  // then the next robot of the same round, if any
    next_.reach(NextDecision::kForever, this);
    return why;
}

const RunResult& Stepper::result() const noexcept {
    return sim_.result();
}

void Stepper::on_event(const Simulation& sim, const Event& e) {
    if (e.robot < 0) return;
    const auto r = static_cast<std::size_t>(e.robot);
    if (e.type == EventType::hop_arrive) {
        rewards_[r] += 1.0;  // one segment moved
    } else if (e.type == EventType::task_complete) {
        rewards_[r] += to_steps(sim.now()) - sim.robots()[r].work_started_steps();  // units worked
    }
}

}  // namespace seqalloc
