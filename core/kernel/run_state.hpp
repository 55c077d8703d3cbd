// core/kernel/run_state.hpp — the state of one run in named parts (internal to the kernel).
//
// Simulation (core/kernel/simulation.hpp) keeps its state in five parts (RunState, its private
// base), each a plain value (so a copied Simulation copies them all) that clears itself for a
// new run and contributes its own share of Simulation::future_key:
//   TasksState     the field, every task's status, the lowest free task
//   RobotsState    every robot's view, the committed positions, the counts over them
//   ScheduleState  the event queue, now, the decision-round timing, the paused robots
//   Counters       the figures so far (RunResult), the run's end and time cap
//   FailureState   the failure plan, the lifetime streams, splits (empty without failures)
// A field added to a part is cleared, copied and keyed where the part's others are; a part
// added to RunState is cleared in Simulation::clear_run and keyed in future_key. The decision
// rounds reach the parts through RoundKernel (core/kernel/decision_rounds.hpp) only.
//
//   tasks_.start(info.segments);  robots_.start(n);          // reset(): the start of a run
//   tasks_.set_field(field, info.segments);  robots_.derive(info.segments);  ...  // clear_run()
//   robots_.key(out, now);  tasks_.key(out);  schedule_.key(out);              // future_key()
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/kernel/event_queue.hpp"
#include "core/kernel/run_result.hpp"
#include "core/kernel/task_field.hpp"
#include "core/world/failure_config.hpp"
#include "seqalloc/observation.hpp"
#include "seqalloc/random.hpp"

namespace seqalloc {

// How many robots have a value at or below a segment, for values that move forward a
// few segments at a time: a query is O(1), moving one value by d segments O(d). It
// keeps the per-hop connectivity check and the per-decision "someone behind" check
// independent of the robot count.
class AtOrBelow {
public:
    // From `n` values value_of(0 .. n - 1) (values above `segments` count nowhere).
    template <class ValueOf>
    void build(std::size_t n, int segments, ValueOf value_of) {
        top_ = segments < 0 ? 0 : segments;
        le_.assign(static_cast<std::size_t>(top_) + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            const int v = value_of(i);
            if (v <= top_) ++le_[static_cast<std::size_t>(v < 0 ? 0 : v)];
        }
        for (std::size_t x = 1; x < le_.size(); ++x) le_[x] += le_[x - 1];
    }
    int count(int x) const noexcept {  // values <= x
        if (x < 0) return 0;
        return le_[static_cast<std::size_t>(x < top_ ? x : top_)];
    }
    // One value moves from x to x + 1 (a hop): the common case, one decrement.
    void step(int x) noexcept {
        if (x >= 0 && x <= top_) --le_[static_cast<std::size_t>(x)];
    }
    // One value moves from `from` to `to` (values above the last segment count nowhere).
    void move(int from, int to) noexcept {
        const int cap = top_ + 1;
        if (from < to) {
            for (int x = from < 0 ? 0 : from, end = to < cap ? to : cap; x < end; ++x)
                --le_[static_cast<std::size_t>(x)];
        } else {
            for (int x = to < 0 ? 0 : to, end = from < cap ? from : cap; x < end; ++x)
                ++le_[static_cast<std::size_t>(x)];
        }
    }

private:
    std::vector<int> le_;  // le_[x]: values <= x, x = 0 .. segments
    int top_ = 0;
};

// The tasks: the realised field, every segment's status (segment 0 is the start: done), and
// the lowest segment whose task nobody holds (n_s + 1 when none).
struct TasksState {
    TaskField field;
    std::vector<TaskView> views;
    int lowest_free = 1;

    void start(int segments);  // every task free
    // The run's field; lowest_free from the status as it is (a restored sandbox's so far).
    void set_field(const TaskField& f, int segments);
    // lowest_free on to the next free task (or n_s + 1 = `segments` + 1).
    void skip_to_free(int segments) noexcept {
        while (lowest_free <= segments &&
               views[static_cast<std::size_t>(lowest_free)].status != TaskStatus::free)
            ++lowest_free;
    }
    // Every task's status and the holder of those assigned.
    void key(std::vector<std::int64_t>& out) const;
};

// The robots: the views policies see, the committed position of each (its hop target, packed
// for the connectivity rule; a failed robot's counts nowhere: n_s + 1), the counts over the
// committed positions and the action targets, how many are alive and how many finished.
struct RobotsState {
    std::vector<RobotView> views;
    std::vector<int> committed;
    AtOrBelow committed_at;  // of committed
    AtOrBelow target_at;     // of the action targets (a failed robot's while a repair is due)
    int alive = 0;           // robots not failed (the run ends when all of them are finished)
    int finished = 0;        // robots finished (derive() leaves the count to the caller)

    void start(std::size_t n);  // every robot at segment 0 (derive() follows)
    // committed, the counts and alive from the views; finished = 0.
    void derive(int segments);
    // The views, a phase start only where a pending event follows from it, times from `now`.
    void key(std::vector<std::int64_t>& out, Tick now) const;
};

// The future event list and the time: now, the scheduled decision round and the floor the
// protocol rounds hold rounds back to, the robots freed since the last round, the paused
// robots (a list per segment through pause_next, -1 ends it, so a hop wakes only the robots
// paused within reach ahead of it) and their resume flags.
struct ScheduleState {
    EventQueue queue;
    Tick now = 0;
    Tick round_at = -1;    // tick of the scheduled decision round, -1 when none
    Tick round_floor = 0;  // no round before this tick (a protocol round under way)
    bool pause = false;    // RoundKernel::pause(): advance() returns after the current event
    std::vector<int> pause_head;
    std::vector<int> pause_next;
    std::vector<int> wake;  // scratch of Simulation::wake_paused
    // Robots that became free since the last decision round (ideal rounds decide for these).
    std::vector<int> fresh_deciders;
    std::vector<int> round_deciders;  // the ones of the round under way
    std::vector<Tick> pause_since;
    std::vector<std::uint8_t> resume_pending;
    int paused_count = 0;

    // Nothing pending at `start`; the queue sized for one event per robot plus
    // `failure_events`.
    void clear(std::size_t robots, int segments, Tick start, std::size_t failure_events);
    // The resume flags, the robots freed since the last round, the round's timing and the
    // pending events in the order they will run, times from now.
    void key(std::vector<std::int64_t>& out) const;
};

// What is counted as the run goes (counters no rule reads, left out of future_key), the
// figures so far, whether the run ended and its time cap.
struct Counters {
    Tick wait_ticks = 0;
    Tick hold_ticks = 0;
    long long hops_done = 0;
    Tick work_ticks_done = 0;
    bool ended = false;
    Tick time_cap = 0;
    RunResult result;

    // Zero from `start`, the tasks done and lost so far counted, the cap from the field's load.
    void clear(const ScenarioInfo& info, const TasksState& tasks, Tick start);
};

// Robot failures: the run's plan (empty: none; sandboxes assume none), a lifetime stream per
// robot (mtbf), per robot the first event sequence scheduled since its last failure (its
// older events are dropped; empty: the run has no failures), the work kept on released tasks
// (failure_work = kept), and the chain's splits. A value, so a copied Simulation (a sandbox's
// clone) goes on with its own; empty (mtbf 0, no repair, nothing scripted) when the run has none.
struct FailureState {
    FailurePlan plan;
    std::vector<Rng> rng;
    std::vector<std::uint64_t> live_since;
    std::vector<Tick> kept_work;
    std::vector<int> live_scratch;  // Simulation::update_split()
    bool split = false;             // some gap between consecutive live robots exceeds k
    Tick split_since = 0;
    Tick split_ticks = 0, split_max_ticks = 0, work_lost_ticks = 0;

    bool on() const noexcept { return !live_since.empty(); }
    void clear();  // no failures (start_failures / assume_failures set them up)
};

// The five parts together: Simulation's state (its private base, so the kernel names them
// tasks_, robots_, ...). RoundKernel holds a reference to it, so a RoundKernel is two
// pointers (passed in registers on every call of the rounds).
struct RunState {
    TasksState tasks_;
    RobotsState robots_;
    ScheduleState schedule_;
    Counters counters_;
    FailureState failures_;
};

}  // namespace seqalloc
