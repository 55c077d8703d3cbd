// core/optimum/scripted_policy.hpp — a policy that replays a recorded schedule, decision by
// decision (the exact optimum's schedules through Simulation::run, docs/optimum.md).
//
//   ScriptedPolicy p(result.schedule);
//   RunResult r = sim.run(p, ctx);           // throws if the run asks another robot
//   p.done();                                // every decision of the schedule was used
#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/optimum/optimum.hpp"
#include "seqalloc/observation.hpp"
#include "seqalloc/policy.hpp"

namespace seqalloc {

class ScriptedPolicy final : public Policy {
public:
    explicit ScriptedPolicy(Schedule schedule) : schedule_(std::move(schedule)) {}

    void begin_run(const RunContext&) override { next_ = 0; }
    // The recorded action of the next decision; throws std::runtime_error when the deciding
    // robot is not the recorded one or the schedule is used up (the run is not the recorded one).
    void rank(const Observation& obs, ActionList& out) override {
        if (next_ >= schedule_.size())
            throw std::runtime_error("scripted policy: decision " + std::to_string(next_ + 1) +
                                     " asked, the schedule has " +
                                     std::to_string(schedule_.size()));
        const Decision& d = schedule_[next_];
        if (obs.self != d.robot)
            throw std::runtime_error("scripted policy: decision " + std::to_string(next_ + 1) +
                                     " is robot " + std::to_string(obs.self) +
                                     "'s, the schedule has robot " + std::to_string(d.robot));
        out.push_back(d.action);
        ++next_;
    }
    bool done() const noexcept { return next_ == schedule_.size(); }
    std::size_t used() const noexcept { return next_; }

private:
    Schedule schedule_;
    std::size_t next_ = 0;
};

}  // namespace seqalloc
