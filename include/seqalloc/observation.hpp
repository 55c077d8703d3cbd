// seqalloc/observation.hpp — everything a policy is allowed to see at a decision.
//
// An Observation holds the robots' positions and activities and, per segment, the
// task status and its prior. It has no field for the realised load of an unfinished
// task: the kernel keeps those in memory that no Observation points to (§II: a robot
// learns a task's load only when it completes it).
//
//   for (int s : obs.free_tasks_within_reach())        // nearest first, my own segment included
//       out.push_back({s - obs.position(), true});
//   if (!obs.move_would_pause(2)) ...  // would a move of 2 keep the chain (§IV-C)?
#pragma once
#include <span>

#include "seqalloc/action.hpp"
#include "seqalloc/types.hpp"

namespace seqalloc {

struct RobotView {
    int id = 0;
    int position = 0;       // segment the robot stands on (0 = the start, before segment 1)
    int hop_target = 0;     // segment it is committed to: position + 1 while a hop is under way
    int action_target = 0;  // where its current action ends
    int task_segment = -1;  // segment of the task it holds, -1 when none
    Activity activity = Activity::deciding;
    Tick work_started = 0;  // when it started its current task (the elapsed part is known)
    Tick since = 0;         // when its current phase (hop, work, pause, hold) began

    // The two times above in time steps. The fields stay kernel ticks because the kernel
    // keeps its robots in RobotViews and hands them to every decision without a copy; a
    // view in steps built per decision costs 8% of a greedy run's instructions (case 1).
    double work_started_steps() const noexcept { return to_steps(work_started); }
    // False for a failed robot: it neither works, moves nor relays, and the connectivity rule
    // and the helpers below (gap_behind_at, nearest_behind, ...) leave it out.
    bool alive() const noexcept { return activity != Activity::failed; }
    double since_steps() const noexcept { return to_steps(since); }
};

struct TaskView {
    TaskStatus status = TaskStatus::free;
    int holder = -1;         // robot that holds or did the task, -1 when free
    float done_load = 0.0f;  // the realised load, known only once done (0 before)
};

struct Observation;

// The segments from..to (ascending) whose task is free, without allocating.
class FreeTasks {
public:
    class iterator {
    public:
        iterator(const Observation* o, int s, int to) noexcept : o_(o), s_(s), to_(to) { skip(); }
        int operator*() const noexcept { return s_; }
        iterator& operator++() noexcept {
            ++s_;
            skip();
            return *this;
        }
        bool operator==(const iterator& other) const noexcept { return s_ == other.s_; }

    private:
        inline void skip() noexcept;
        const Observation* o_;
        int s_, to_;
    };
    FreeTasks(const Observation* o, int from, int to) noexcept
        : o_(o), from_(from), to_(to < from ? from - 1 : to) {}
    iterator begin() const noexcept { return {o_, from_, to_}; }
    iterator end() const noexcept { return {o_, to_ + 1, to_}; }

private:
    const Observation* o_;
    int from_, to_;
};

struct Observation {
    const ScenarioInfo* scenario = nullptr;
    Tick now = 0;
    int self = 0;                       // index of the deciding robot in `robots`
    std::span<const RobotView> robots;  // every robot the decider knows of, by id
    std::span<const TaskView> tasks;    // index = segment, 0..n_s (segment 0 holds no task)
    std::span<const Action> earlier;    // actions already chosen in this decision round
    int round_index = 0;                // how many robots decided before this one in the round
    // Partitioned rounds (RoundControl::partition): the decider's group, 0 = the rear-most
    // group of the round, and whether it is in the policy maintain group (it should decide
    // as the base policy would). Unpartitioned rounds: group -1, maintain false.
    int group = -1;
    bool maintain = false;

    const RobotView& me() const noexcept { return robots[static_cast<std::size_t>(self)]; }
    int position() const noexcept { return me().position; }
    int reach() const noexcept { return scenario->reach; }
    int segments() const noexcept { return scenario->segments; }
    double now_steps() const noexcept { return to_steps(now); }

    TaskStatus status(int segment) const noexcept {
        if (segment <= 0 || segment > segments()) return TaskStatus::done;  // no task there
        return tasks[static_cast<std::size_t>(segment)].status;
    }
    // Prior expected load of an unfinished task, 0 once done (the encoding of Fig. 7).
    double expected_load(int segment) const noexcept {
        return status(segment) == TaskStatus::done ? 0.0 : scenario->expected_load(segment);
    }

    // The farthest segment one action can reach: min(position + k, n_s).
    int last_in_reach() const noexcept {
        const int last = position() + reach();
        return last < segments() ? last : segments();
    }
    // The free tasks from my own segment to last_in_reach(), nearest first.
    FreeTasks free_tasks_within_reach() const noexcept {
        return {this, position() < 1 ? 1 : position(), last_in_reach()};
    }

    // The gap behind me once I stand on segment x: x minus the committed position of the
    // nearest other robot at or behind x - 1, or -1 when nobody is behind (I am the rear).
    int gap_behind_at(int x) const noexcept {
        int behind = -1;
        for (const RobotView& r : robots)
            if (r.id != me().id && r.alive() && r.hop_target <= x - 1 && r.hop_target > behind)
                behind = r.hop_target;
        return behind < 0 ? -1 : x - behind;
    }
    // The gap a move of `forward` segments would open behind me at its end.
    int gap_after(int forward) const noexcept { return gap_behind_at(position() + forward); }
    // Would such a move be paused by the connectivity rule (§IV-C) as the robots stand now:
    // some hop of it would leave more than k segments to the robot behind.
    bool move_would_pause(int forward) const noexcept {
        for (int x = position() + 1; x <= position() + forward; ++x)
            if (gap_behind_at(x) > reach()) return true;
        return false;
    }

    // The n-th nearest robot behind (n = 1, 2, ...) by committed position, or nullptr; failed
    // robots are not counted.
    // Robots on the same segment count as behind when their id is lower.
    const RobotView* nearest_behind(int n) const noexcept { return nearest(n, false); }
    const RobotView* nearest_ahead(int n) const noexcept { return nearest(n, true); }

private:
    const RobotView* nearest(int n, bool ahead) const noexcept {
        // Few robots: select the n-th closest by repeated scans (no allocation).
        const RobotView& m = me();
        auto key = [](const RobotView& r) { return static_cast<long>(r.hop_target) * 4096 + r.id; };
        const long mine = key(m);
        long bound = mine;
        const RobotView* found = nullptr;
        for (int i = 0; i < n; ++i) {
            found = nullptr;
            for (const RobotView& r : robots) {
                if (!r.alive()) continue;
                const long kr = key(r);
                if (ahead ? (kr > bound && (!found || kr < key(*found)))
                          : (kr < bound && (!found || kr > key(*found))))
                    found = &r;
            }
            if (!found) return nullptr;
            bound = key(*found);
        }
        return found;
    }
};

inline void FreeTasks::iterator::skip() noexcept {
    while (s_ <= to_ && o_->status(s_) != TaskStatus::free) ++s_;
}

}  // namespace seqalloc
