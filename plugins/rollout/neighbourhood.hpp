// plugins/rollout/neighbourhood.hpp — the part of the pipeline a decision's lookahead can
// reach (sandbox=local; docs/rollout.md, "The partitioned rollout").
//
// Within m steps a robot moves at most ⌈m / n_l⌉ segments, and what one robot does reaches
// another only through the tasks within reach k of both and through the gap rule between
// neighbours. The neighbourhood of a decider at segment p is, on each side, its N nearest
// robots (option `neighbours`; by default N = max(4, ⌈m / n_l⌉ / k); by committed position,
// then id) among those whose committed
// position lies within R = k (⌈m / n_l⌉ + 2) segments of p, and the segments from k
// behind the rear-most of them to 2k + ⌈m / n_l⌉ beyond the front-most, re-based so that a
// sandbox built on it costs the same whatever the robot count and pipeline length. Robots
// outside are left out, so the rear-most robot kept moves as if nobody were behind it (an
// approximation: docs/rollout.md measures what it costs); a task one of them holds stays
// assigned to nobody.
//
//   Neighbourhood hood;
//   const Observation& local = hood.view(obs, horizon);   // valid until the next view()
//   auto box = host.make_sandbox(local, rng);              // local.self: the decider
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <seqalloc/observation.hpp>
#include <utility>
#include <vector>

namespace seqalloc::rollout {

class Neighbourhood {
public:
    // The decider's neighbourhood for a lookahead of `horizon` steps, as an Observation of a
    // smaller pipeline (its own ScenarioInfo; robot ids renumbered in id order).
    // `neighbours` robots on each side; 0: max(4, ⌈m / n_l⌉ / k) (docs/rollout.md measures it).
    explicit Neighbourhood(int neighbours = 0) : neighbours_(neighbours) {}

    const Observation& view(const Observation& obs, double horizon) {
        const ScenarioInfo& info = *obs.scenario;
        const int k = info.reach;
        // Segments a robot can move within the horizon (no more than the pipeline has).
        const double reach_steps = std::ceil(horizon / std::max(1, info.move_steps));
        const int moves =
            reach_steps < info.segments ? static_cast<int>(reach_steps) : info.segments;
        const int per_side = neighbours_ > 0 ? neighbours_ : std::max(4, (moves + k - 1) / k);
        select(obs, static_cast<long long>(k) * (moves + 2), per_side);
        int rear = obs.me().hop_target, front = rear;
        local_of_.assign(obs.robots.size(), -1);
        robots_.clear();
        for (const RobotView& r : obs.robots) {  // in id order
            if (!keep_[static_cast<std::size_t>(r.id)]) continue;
            local_of_[static_cast<std::size_t>(r.id)] = static_cast<int>(robots_.size());
            robots_.push_back(r);
            rear = std::min(rear, std::min(r.position, r.hop_target));
            front = std::max(front, std::max(r.action_target, r.hop_target));
        }
        // k segments behind the rear-most kept (the state window of Fig. 7 reaches k back),
        // re-based by a multiple of l_sens so that every segment keeps its prior (is_high).
        int base = std::max(0, rear - k - 1);
        if (info.high_every > 0) base -= base % info.high_every;
        const int last = std::min(info.segments, front + 2 * k + moves);
        info_ = info;
        info_.segments = last - base;
        info_.robots = static_cast<int>(robots_.size());
        for (RobotView& r : robots_) {
            r.id = local_of_[static_cast<std::size_t>(r.id)];
            r.position -= base;
            r.hop_target -= base;
            r.action_target -= base;
            if (r.task_segment >= 0) r.task_segment -= base;
        }
        tasks_.assign(static_cast<std::size_t>(info_.segments) + 1, TaskView{});
        tasks_[0].status = TaskStatus::done;  // segment 0 holds no task, as in the kernel
        for (int s = 1; s <= info_.segments; ++s) {
            TaskView t = obs.tasks[static_cast<std::size_t>(s + base)];
            if (t.holder >= 0) t.holder = local_of_[static_cast<std::size_t>(t.holder)];
            tasks_[static_cast<std::size_t>(s)] = t;
        }
        obs_ = obs;
        obs_.scenario = &info_;
        obs_.robots = robots_;
        obs_.tasks = tasks_;
        obs_.self = local_of_[static_cast<std::size_t>(obs.self)];
        return obs_;
    }

private:
    // keep_[id]: the decider and, on each side, its `per_side` nearest robots (by
    // committed position, then id) within `radius` segments.
    void select(const Observation& obs, long long radius, int per_side) {
        const RobotView& me = obs.me();
        auto key = [](const RobotView& r) {
            return static_cast<long>(r.hop_target) * 65536 + r.id;
        };
        const long mine = key(me);
        behind_.clear();
        ahead_.clear();
        for (const RobotView& r : obs.robots) {
            if (r.id == me.id || std::abs(r.hop_target - me.hop_target) > radius) continue;
            (key(r) < mine ? behind_ : ahead_).push_back({std::abs(key(r) - mine), r.id});
        }
        keep_.assign(obs.robots.size(), 0);
        keep_[static_cast<std::size_t>(me.id)] = 1;
        for (auto* side : {&behind_, &ahead_}) {
            const auto n = std::min(side->size(), static_cast<std::size_t>(per_side));
            std::nth_element(side->begin(), side->begin() + static_cast<long>(n), side->end());
            for (std::size_t i = 0; i < n; ++i)
                keep_[static_cast<std::size_t>((*side)[i].second)] = 1;
        }
    }

    int neighbours_;
    std::vector<std::pair<long, int>> behind_, ahead_;  // (distance key, id)
    std::vector<std::uint8_t> keep_;
    ScenarioInfo info_;
    std::vector<int> local_of_;  // per robot id of the full view: its local id, -1 outside
    std::vector<RobotView> robots_;
    std::vector<TaskView> tasks_;
    Observation obs_;
};

}  // namespace seqalloc::rollout
