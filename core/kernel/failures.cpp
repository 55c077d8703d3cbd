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
    failure_plan_ = plan;
    const auto n = robots_.size();
    live_since_.assign(n, 0);
    if (plan.keep_work) kept_work_.assign(tasks_.size(), 0);
    for (const ScriptedFailure& f : plan.scripted)  // list order breaks ties at one tick
        if (f.at <= time_cap_) queue_.push(f.at, EventType::robot_fail, f.robot, kScripted);
    if (plan.mtbf_ticks > 0) {
        // One sub-stream per robot, so one robot's repairs never shift another's lifetimes.
        Rng base = stream(setup.seed, setup.run, Purpose::failure);
        failure_rng_.clear();
        for (std::size_t i = 0; i < n; ++i) failure_rng_.emplace_back(base.next_u64());
        for (std::size_t i = 0; i < n; ++i) schedule_lifetime(static_cast<int>(i));
    }
}

void Simulation::assume_failures(double mtbf_ticks, Rng& rng) {
    if (!(mtbf_ticks > 0)) return;
    failure_plan_ = FailurePlan{};
    failure_plan_.mtbf_ticks = mtbf_ticks;
    const auto n = robots_.size();
    live_since_.assign(n, 0);
    failure_rng_.clear();
    for (std::size_t i = 0; i < n; ++i) failure_rng_.emplace_back(rng.next_u64());
    for (std::size_t i = 0; i < n; ++i)
        if (robots_[i].alive()) schedule_lifetime(static_cast<int>(i));
}

void Simulation::schedule_lifetime(int r) {
    const double life =
        failure_rng_[static_cast<std::size_t>(r)].exponential(failure_plan_.mtbf_ticks);  // ticks
    // Beyond the time cap it can never happen in this run (and the tick sum cannot overflow).
    if (life > static_cast<double>(time_cap_ - now_)) return;
    queue_.push(now_ + static_cast<Tick>(std::llround(life)), EventType::robot_fail, r, kDrawn);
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
    return EventQueue::sequence_of(e) < live_since_[static_cast<std::size_t>(e.robot)];
}

void Simulation::fail(int r) {
    const auto ri = static_cast<std::size_t>(r);
    RobotView& rv = robots_[ri];
    if (!rv.alive()) return;  // a scripted failure of a robot that is down already
    if (result_.failure.failures == kMaxFailuresPerRun) {  // this one would be one too many
        ended_ = true;
        result_.status = RunStatus::timeout;
        result_.completion_steps = to_steps(now_);
        return;
    }
    ++result_.failure.failures;
    live_since_[ri] = queue_.next_sequence();  // its pending events are dropped
    stop_activity(r);
    release_task(r);
    // Out of the chain: its committed position counts nowhere. Its action target stays where
    // it stopped while a repair is due (it will be back there, so the tasks ahead of it are
    // not lost), else it leaves too.
    committed_at_.move(committed_[ri], gone());
    committed_[ri] = gone();
    const bool back = failure_plan_.repair_ticks > 0;
    target_at_.move(rv.action_target, back ? rv.position : gone());
    rv.action_target = rv.hop_target = rv.position;
    rv.activity = Activity::failed;
    rv.since = now_;
    --alive_;
    if (back) {
        queue_.push(now_ + failure_plan_.repair_ticks, EventType::robot_repair, r);
    }
    lose_unreachable(r);
    wake_all_paused();  // a robot whose only robot behind was r may go on now
    update_split();
}

// What the robot was doing ends: a hop is not completed (it stays on the segment it left), a
// pause or hold ends, work done on its task is lost or kept.
void Simulation::stop_activity(int r) {
    const auto ri = static_cast<std::size_t>(r);
    RobotView& rv = robots_[ri];
    resume_pending_[ri] = 0;
    switch (rv.activity) {
        case Activity::paused:
            wait_ticks_ += now_ - pause_since_[ri];
            --paused_count_;
            pause_list_remove(r);
            break;
        case Activity::working: {
            const Tick done = now_ - rv.work_started;
            if (!kept_work_.empty()) {
                kept_work_[static_cast<std::size_t>(rv.task_segment)] += done;
                work_ticks_done_ += done;
            } else {
                work_lost_ticks_ += done;
            }
            break;
        }
        case Activity::holding:  // hold() counted the whole step
            hold_ticks_ -= std::max<Tick>(0, rv.since + kTicksPerStep - now_);
            break;
        case Activity::finished:
            --finished_count_;
            break;
        default:
            break;
    }
}

// The task it held (working on it, or on its way) is free again.
void Simulation::release_task(int r) {
    RobotView& rv = robots_[static_cast<std::size_t>(r)];
    const int s = rv.task_segment;
    rv.task_segment = -1;
    if (s < 1 || s > info_.segments) return;
    TaskView& t = tasks_[static_cast<std::size_t>(s)];
    if (t.status != TaskStatus::assigned || t.holder != r) return;
    t.status = TaskStatus::free;
    t.holder = -1;
    ++result_.failure.tasks_released;
    lowest_free_ = std::min(lowest_free_, s);
}

// Free tasks behind every robot that can still do them (no action of a live robot, and no
// failed robot awaiting repair, ends at or behind them) are lost: robots only move forward.
// Counting robots at or below a segment is monotone, so they are the lowest free ones.
void Simulation::lose_unreachable(int by) {
    while (lowest_free_ <= info_.segments && target_at_.count(lowest_free_) == 0) {
        TaskView& t = tasks_[static_cast<std::size_t>(lowest_free_)];
        t.status = TaskStatus::lost;
        t.holder = by;
        ++result_.failure.tasks_lost;
        skip_to_free();
    }
}

void Simulation::repair(int r) {
    const auto ri = static_cast<std::size_t>(r);
    RobotView& rv = robots_[ri];
    ++result_.failure.repairs;
    ++alive_;
    live_since_[ri] = queue_.next_sequence();
    committed_at_.move(gone(), rv.position);
    committed_[ri] = rv.hop_target = rv.position;
    if (!failure_rng_.empty()) schedule_lifetime(r);  // memoryless: a new lifetime
    become_free(r);  // decides again where it stopped (its action target stayed there)
    wake_paused(rv.position);
    update_split();
}

void Simulation::wake_all_paused() {
    if (paused_count_ == 0) return;
    for (std::size_t j = 0; j < robots_.size(); ++j) {
        const RobotView& o = robots_[j];
        if (o.activity == Activity::paused && !resume_pending_[j] &&
            can_stand(static_cast<int>(j), o.position + 1)) {
            resume_pending_[j] = 1;
            queue_.push(now_, EventType::resume, static_cast<int>(j));
        }
    }
}

// Is some gap between consecutive live robots (committed positions) wider than k? Runs at
// failures and repairs, and after every hop while the chain is split: never without failures.
void Simulation::update_split() {
    live_scratch_.clear();
    for (int c : committed_)
        if (c <= info_.segments) live_scratch_.push_back(c);
    std::sort(live_scratch_.begin(), live_scratch_.end());
    bool split = false;
    for (std::size_t i = 1; i < live_scratch_.size() && !split; ++i)
        split = live_scratch_[i] - live_scratch_[i - 1] > info_.reach;
    if (split && !split_) {
        split_ = true;
        split_since_ = now_;
        ++result_.failure.splits;
    } else if (!split && split_) {
        split_ = false;
        close_split();
    }
}

void Simulation::close_split() noexcept {
    split_ticks_ += now_ - split_since_;
    split_max_ticks_ = std::max(split_max_ticks_, now_ - split_since_);
}

}  // namespace seqalloc
