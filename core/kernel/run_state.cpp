// core/kernel/run_state.cpp — each part of a run's state clears itself and keys its share
// (core/kernel/run_state.hpp).
#include "core/kernel/run_state.hpp"

#include <algorithm>
#include <limits>

namespace seqalloc {

void TasksState::start(int segments) {
    views.assign(static_cast<std::size_t>(segments) + 1, TaskView{});
    views[0].status = TaskStatus::done;  // segment 0 is the start: no task
}

void TasksState::set_field(const TaskField& f, int segments) {
    field = f;
    lowest_free = 1;
    skip_to_free(segments);
}

void TasksState::key(std::vector<std::int64_t>& out) const {
    for (const TaskView& t : views)
        out.push_back(static_cast<std::int64_t>(t.status) * 65536 +
                      (t.status == TaskStatus::assigned ? t.holder + 1 : 0));
}

void RobotsState::start(std::size_t n) {
    views.assign(n, RobotView{});
    for (std::size_t i = 0; i < n; ++i) views[i].id = static_cast<int>(i);
}

void RobotsState::derive(int segments) {
    const auto n = views.size();
    const int gone = segments + 1;  // a position counted nowhere
    committed.resize(n);
    alive = 0;
    finished = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const bool live = views[i].alive();  // a failed robot counts nowhere (docs/model.md)
        alive += live ? 1 : 0;
        committed[i] = live ? views[i].hop_target : gone;
    }
    committed_at.build(n, segments, [this](std::size_t i) { return committed[i]; });
    target_at.build(n, segments, [this, gone](std::size_t i) {
        return views[i].alive() ? views[i].action_target : gone;
    });
}

void RobotsState::key(std::vector<std::int64_t>& out, Tick now) const {
    // A phase start is read by a rule only while its event is pending (moving: the hop's
    // arrival, working: the completion, holding: the hold's end); elsewhere it only feeds
    // counters and Observations, so it is left out (else equal futures would differ).
    for (const RobotView& rv : views) {
        const bool timed = rv.activity == Activity::moving || rv.activity == Activity::working ||
                           rv.activity == Activity::holding;
        out.insert(out.end(), {rv.position, rv.hop_target, rv.action_target, rv.task_segment,
                               static_cast<std::int64_t>(rv.activity),
                               rv.activity == Activity::working ? rv.work_started - now : 0,
                               timed ? rv.since - now : 0});
    }
}

void ScheduleState::clear(std::size_t robots, int segments, Tick start,
                          std::size_t failure_events) {
    pause_head.assign(static_cast<std::size_t>(segments) + 1, -1);
    pause_next.assign(robots, -1);
    wake.resize(robots);
    fresh_deciders.clear();
    round_deciders.clear();
    pause_since.assign(robots, 0);
    resume_pending.assign(robots, 0);
    paused_count = 0;
    // Pending events: about one per robot (the queue's layout follows).
    queue.clear(robots + 2 + failure_events);
    now = start;
    round_at = -1;
    round_floor = 0;
    pause = false;
}

void ScheduleState::key(std::vector<std::int64_t>& out) const {
    for (const std::uint8_t f : resume_pending) out.push_back(f);
    out.push_back(static_cast<std::int64_t>(fresh_deciders.size()));
    out.insert(out.end(), fresh_deciders.begin(), fresh_deciders.end());
    out.push_back(round_at < 0 ? -1 : round_at - now);
    out.push_back(std::max<Tick>(0, round_floor - now));
    const std::span<const Event> pending = queue.pending();
    out.push_back(static_cast<std::int64_t>(pending.size()));
    const auto emit = [&](std::span<const Event> events) {
        for (const Event& e : events)
            out.insert(out.end(),
                       {e.time - now, static_cast<std::int64_t>(e.type), e.robot, e.arg});
    };
    if (std::is_sorted(pending.begin(), pending.end(), runs_before)) {  // the few-event layout
        emit(pending);
    } else {
        std::vector<Event> events(pending.begin(), pending.end());
        std::sort(events.begin(), events.end(), runs_before);
        emit(events);
    }
}

void Counters::clear(const ScenarioInfo& info, const TasksState& tasks, Tick start) {
    wait_ticks = hold_ticks = 0;
    hops_done = 0;
    work_ticks_done = 0;
    ended = false;
    result = RunResult{};
    result.total_load = tasks.field.total();
    result.trace_hash = 0xcbf29ce484222325ULL;
    for (std::size_t s = 1; s < tasks.views.size(); ++s) {  // a restored sandbox's, so far
        result.tasks_done += tasks.views[s].status == TaskStatus::done;
        result.failure.tasks_lost += tasks.views[s].status == TaskStatus::lost;
    }
    // A generous cap: ten times one robot doing every task and walking the whole line
    // (saturated: extreme but valid inputs must not overflow the tick type).
    const double cap_steps = 10.0 * (static_cast<double>(result.total_load) +
                                     static_cast<double>(info.segments) * info.move_steps + 100.0);
    const double max_ticks = static_cast<double>(std::numeric_limits<Tick>::max() / 4);
    time_cap = cap_steps * kTicksPerStep >= max_ticks - static_cast<double>(start)
                   ? static_cast<Tick>(max_ticks)
                   : start + static_cast<Tick>(cap_steps) * kTicksPerStep;
}

void FailureState::clear() {
    plan = FailurePlan{};  // start() sets the run's; a restored sandbox has none
    rng.clear();
    live_since.clear();
    kept_work.clear();
    split = false;
    split_since = split_ticks = split_max_ticks = work_lost_ticks = 0;
}

}  // namespace seqalloc
