// python/src/py_observation.hpp — an Observation that owns its data, for Python.
//
// A seqalloc::Observation is a view (spans into the kernel's state, valid during one decision).
// Python keeps objects as long as it likes, so the module copies: robots, task status, earlier
// actions and the scenario's priors. view() gives back a seqalloc::Observation over the copy,
// so every helper (free_tasks_within_reach, move_would_pause, ...) is the C++ one.
#pragma once
#include <seqalloc/observation.hpp>

#include <vector>

namespace seqalloc::pyobs {

struct OwnedObservation {
    ScenarioInfo info;
    Tick now = 0;
    int self = 0;
    std::vector<RobotView> robots;
    std::vector<TaskView> tasks;
    std::vector<Action> earlier;
    int round_index = 0;
    int group = -1;
    bool maintain = false;

    static OwnedObservation copy(const Observation& o) {
        OwnedObservation c;
        c.info = *o.scenario;
        c.now = o.now;
        c.self = o.self;
        c.robots.assign(o.robots.begin(), o.robots.end());
        c.tasks.assign(o.tasks.begin(), o.tasks.end());
        c.earlier.assign(o.earlier.begin(), o.earlier.end());
        c.round_index = o.round_index;
        c.group = o.group;
        c.maintain = o.maintain;
        return c;
    }
    Observation view() const {
        Observation o;
        o.scenario = &info;
        o.now = now;
        o.self = self;
        o.robots = robots;
        o.tasks = tasks;
        o.earlier = earlier;
        o.round_index = round_index;
        o.group = group;
        o.maintain = maintain;
        return o;
    }
};

}  // namespace seqalloc::pyobs
