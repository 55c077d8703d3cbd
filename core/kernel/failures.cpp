// core/kernel/failures.cpp — robot failures in the kernel (docs/model.md, "Robot failures").
//
// A failure is an event (robot_fail, after every other event at its tick): the robot stops,
// releases the task it held, leaves the chain (its committed position counts nowhere) and, when
// that opens a gap of more than k segments, splits it until the rear part closes the gap. A task
// no robot can reach any more (robots only move forward) is lost. A repair (robot_repair) brings
// the robot back where it stopped. None of this runs without a plan: with mtbf = 0 and
// failures = none a run draws, schedules and traces exactly what it did before.
#include <algorithm>

#include "core/kernel/decision_rounds.hpp"
#include "core/kernel/simulation.hpp"

namespace seqalloc {

namespace {
// robot_fail's arg: a scripted failure stays pending whatever happens before it; a drawn one
// is one lifetime, dropped when the robot fails otherwise (a repair draws a new one).
constexpr int kScripted = 0;
constexpr int kDrawn = 1;
// A run that reaches this many failures ends with status timeout: with tiny mtbf and repair
// times (valid, down to one tick each) failures would otherwise fill the time cap, for hours.
constexpr std::uint64_t kMaxFailuresPerRun = 1'000'000;
}  // namespace

void Simulation::start_failures(const RunSetup& setup) {
    const FailurePlan& plan = *setup.failures;
    failures_.plan = plan;
    const auto n = robots_.views.size();
    failures_.live_since.assign(n, 0);
    if (plan.keep_work) failures_.kept_work.assign(tasks_.views.size(), 0);
    for (const ScriptedFailure& f : plan.scripted)  // list order breaks ties at one tick
        if (f.at <= counters_.time_cap)
            schedule_.queue.push(f.at, EventType::robot_fail, f.robot, kScripted);
    if (plan.mtbf_ticks > 0) {
        // One sub-stream per robot, so one robot's repairs never shift another's lifetimes.
        Rng base = stream(setup.seed, setup.run, Purpose::failure);
        failures_.rng.clear();
        for (std::size_t i = 0; i < n; ++i) failures_.rng.emplace_back(base.next_u64());
        for (std::size_t i = 0; i < n; ++i) schedule_lifetime(static_cast<int>(i));
    }
}

void Simulation::assume_failures(double mtbf_ticks, Rng& rng) {
    if (!(mtbf_ticks > 0)) return;
    failures_.plan = FailurePlan{};
    failures_.plan.mtbf_ticks = mtbf_ticks;
    const auto n = robots_.views.size();
    failures_.live_since.assign(n, 0);
    failures_.rng.clear();
    for (std::size_t i = 0; i < n; ++i) failures_.rng.emplace_back(rng.next_u64());
    for (std::size_t i = 0; i < n; ++i)
        if (robots_.views[i].alive()) schedule_lifetime(static_cast<int>(i));
}

void Simulation::schedule_lifetime(int r) {
    const double life =
        failures_.rng[static_cast<std::size_t>(r)].exponential(failures_.plan.mtbf_ticks);  // ticks
    // Beyond the time cap it can never happen in this run (and the tick sum cannot overflow).
    if (life > static_cast<double>(counters_.time_cap - schedule_.now)) return;
    schedule_.queue.push(schedule_.now + static_cast<Tick>(std::llround(life)),
                         EventType::robot_fail, r, kDrawn);
}

bool Simulation::stale(const Event& e) const noexcept {
    switch (e.type) {
        case EventType::task_complete:
        case EventType::hop_arrive:
        case EventType::hold_end:
        case EventType::resume:
            break;
        case EventType::robot_fail:
            if (e.arg == kDrawn) break;
            return false;
        default:
            return false;
    }
    return EventQueue::sequence_of(e) < failures_.live_since[static_cast<std::size_t>(e.robot)];
}

void Simulation::fail(int r) {
    const auto ri = static_cast<std::size_t>(r);
    RobotView& rv = robots_.views[ri];
    if (!rv.alive()) return;  // a scripted failure of a robot that is down already
    if (counters_.result.failure.failures ==
        kMaxFailuresPerRun) {  // this one would be one too many
        counters_.ended = true;
        counters_.result.status = RunStatus::timeout;
        counters_.result.completion_steps = to_steps(schedule_.now);
        return;
    }
    ++counters_.result.failure.failures;
    failures_.live_since[ri] = schedule_.queue.next_sequence();  // its pending events are dropped
    stop_activity(r);
    release_task(r);
    // Out of the chain: its committed position counts nowhere. Its action target stays where
    // it stopped while a repair is due (it will be back there, so the tasks ahead of it are
    // not lost), else it leaves too.
    robots_.committed_at.move(robots_.committed[ri], gone());
    robots_.committed[ri] = gone();
    const bool back = failures_.plan.repair_ticks > 0;
    robots_.target_at.move(rv.action_target, back ? rv.position : gone());
    rv.action_target = rv.hop_target = rv.position;
    rv.activity = Activity::failed;
    rv.since = schedule_.now;
    --robots_.alive;
    if (back) {
        schedule_.queue.push(schedule_.now + failures_.plan.repair_ticks, EventType::robot_repair,
                             r);
    }
    lose_unreachable(r);
    wake_all_paused();  // a robot whose only robot behind was r may go on now
    update_split();
}

// What the robot was doing ends: a hop is not completed (it stays on the segment it left), a
// pause or hold ends, work done on its task is lost or kept.
void Simulation::stop_activity(int r) {
    const auto ri = static_cast<std::size_t>(r);
    RobotView& rv = robots_.views[ri];
    schedule_.resume_pending[ri] = 0;
    switch (rv.activity) {
        case Activity::paused:
            counters_.wait_ticks += schedule_.now - schedule_.pause_since[ri];
            --schedule_.paused_count;
            pause_list_remove(r);
            break;
        case Activity::working: {
            const Tick done = schedule_.now - rv.work_started;
            if (!failures_.kept_work.empty()) {
                failures_.kept_work[static_cast<std::size_t>(rv.task_segment)] += done;
                counters_.work_ticks_done += done;
            } else {
                failures_.work_lost_ticks += done;
            }
            break;
        }
        case Activity::holding:  // hold() counted the whole step
            counters_.hold_ticks -= std::max<Tick>(0, rv.since + kTicksPerStep - schedule_.now);
            break;
        case Activity::finished:
            --robots_.finished;
            break;
        default:
            break;
    }
}

// The task it held (working on it, or on its way) is free again.
void Simulation::release_task(int r) {
    RobotView& rv = robots_.views[static_cast<std::size_t>(r)];
    const int s = rv.task_segment;
    rv.task_segment = -1;
    if (s < 1 || s > info_.segments) return;
    TaskView& t = tasks_.views[static_cast<std::size_t>(s)];
    if (t.status != TaskStatus::assigned || t.holder != r) return;
    t.status = TaskStatus::free;
    t.holder = -1;
    ++counters_.result.failure.tasks_released;
    tasks_.lowest_free = std::min(tasks_.lowest_free, s);
}

// Free tasks behind every robot that can still do them (no action of a live robot, and no
// failed robot awaiting repair, ends at or behind them) are lost: robots only move forward.
// Counting robots at or below a segment is monotone, so they are the lowest free ones.
void Simulation::lose_unreachable(int by) {
    while (tasks_.lowest_free <= info_.segments &&
           robots_.target_at.count(tasks_.lowest_free) == 0) {
        TaskView& t = tasks_.views[static_cast<std::size_t>(tasks_.lowest_free)];
        t.status = TaskStatus::lost;
        t.holder = by;
        ++counters_.result.failure.tasks_lost;
        tasks_.skip_to_free(info_.segments);
    }
}

void Simulation::repair(int r) {
    const auto ri = static_cast<std::size_t>(r);
    RobotView& rv = robots_.views[ri];
    ++counters_.result.failure.repairs;
    ++robots_.alive;
    failures_.live_since[ri] = schedule_.queue.next_sequence();
    robots_.committed_at.move(gone(), rv.position);
    robots_.committed[ri] = rv.hop_target = rv.position;
    if (!failures_.rng.empty()) schedule_lifetime(r);  // memoryless: a new lifetime
    become_free(r);  // decides again where it stopped (its action target stayed there)
    wake_paused(rv.position);
    update_split();
}

void Simulation::wake_all_paused() {
    if (schedule_.paused_count == 0) return;
    for (std::size_t j = 0; j < robots_.views.size(); ++j) {
        const RobotView& o = robots_.views[j];
        if (o.activity == Activity::paused && !schedule_.resume_pending[j] &&
            can_stand(static_cast<int>(j), o.position + 1)) {
            schedule_.resume_pending[j] = 1;
            schedule_.queue.push(schedule_.now, EventType::resume, static_cast<int>(j));
        }
    }
}

// Is some gap between consecutive live robots (committed positions) wider than k? Runs at
// failures and repairs, and after every hop while the chain is split: never without failures.
void Simulation::update_split() {
    failures_.live_scratch.clear();
    for (int c : robots_.committed)
        if (c <= info_.segments) failures_.live_scratch.push_back(c);
    std::sort(failures_.live_scratch.begin(), failures_.live_scratch.end());
    bool split = false;
    for (std::size_t i = 1; i < failures_.live_scratch.size() && !split; ++i)
        split = failures_.live_scratch[i] - failures_.live_scratch[i - 1] > info_.reach;
    if (split && !failures_.split) {
        failures_.split = true;
        failures_.split_since = schedule_.now;
        ++counters_.result.failure.splits;
    } else if (!split && failures_.split) {
        failures_.split = false;
        close_split();
    }
}

void Simulation::close_split() noexcept {
    failures_.split_ticks += schedule_.now - failures_.split_since;
    failures_.split_max_ticks =
        std::max(failures_.split_max_ticks, schedule_.now - failures_.split_since);
}

}  // namespace seqalloc
