#include "core/kernel/simulation.hpp"

#include <algorithm>
#include <iterator>
#include <limits>
#include <stdexcept>

#include "core/kernel/decision_rounds.hpp"

namespace seqalloc {

const char* to_string(RunStatus s) noexcept {
    constexpr const char* kNames[] = {"ok", "timeout", "stalled",
                                      "failed"};  // indexed by the value
    const auto i = static_cast<std::size_t>(s);
    return i < std::size(kNames) ? kNames[i] : "unknown";
}

Simulation::Simulation(const ScenarioInfo& info) : info_(info) {}

RunContext Simulation::start(const TaskField& field, const RunSetup& setup) {
    // Failures are pending from the start (scripted ones, a lifetime and a repair per robot):
    // many of them choose the queue's heap.
    std::size_t pending = 0;
    if (setup.failures && setup.failures->on())
        pending = setup.failures->scripted.size() +
                  (setup.failures->mtbf_ticks > 0 ? 2 * static_cast<std::size_t>(info_.robots) : 0);
    reset(field, pending);
    RunContext ctx = run_context(*this, setup.seed, setup.run, setup.host);
    ctx.rounds = this;
    rounds_ = make_rounds(setup.comm, round_kernel(), setup.seed, setup.run, setup.estimator,
                          rounds_.take());
    // One-way: a policy sees these draws (Observation::group / maintain).
    partition_rng_ = policy_stream(setup.seed, setup.run, Purpose::partition);
    rounds_->set_partition(Partition{false, 1.0, partition_rng_});  // until a policy asks
    if (setup.estimator) setup.estimator->begin_run(ctx);
    if (setup.failures && setup.failures->on()) start_failures(setup);
    return ctx;
}

void Simulation::partition(double p0) {
    if (!(p0 >= 0 && p0 <= 1)) throw std::invalid_argument("partition: p0 must lie in [0, 1]");
    rounds_->set_partition(Partition{true, p0, partition_rng_});
}

void Simulation::clear_run(const TaskField& field, Tick start, std::size_t failure_events) {
    // Part by part (core/kernel/run_state.hpp); the counters read the tasks' status so far.
    tasks_.set_field(field, info_.segments);
    robots_.derive(info_.segments);
    schedule_.clear(robots_.views.size(), info_.segments, start, failure_events);
    counters_.clear(info_, tasks_, start);
    failures_.clear();
}

void Simulation::reset(const TaskField& field, std::size_t failure_events) {
    tasks_.start(info_.segments);
    robots_.start(static_cast<std::size_t>(info_.robots));
    clear_run(field, 0, failure_events);
    for (std::size_t i = 0; i < robots_.views.size(); ++i) become_free(static_cast<int>(i));
}

void Simulation::restore(const Observation& obs, const TaskField& field,
                         std::unique_ptr<DecisionRounds> rounds) {
    rounds_ = std::move(rounds);
    robots_.views.assign(obs.robots.begin(), obs.robots.end());
    tasks_.views.assign(obs.tasks.begin(), obs.tasks.end());
    // With a protocol the Observation may pair an old robot state with newer task status:
    // make them agree, so no task is done twice and none is held by nobody.
    for (RobotView& rv : robots_.views) {
        if (rv.task_segment < 1 || rv.task_segment > info_.segments) {
            rv.task_segment = -1;
            if (rv.activity == Activity::working) rv.activity = Activity::deciding;
            continue;
        }
        TaskView& t = tasks_.views[static_cast<std::size_t>(rv.task_segment)];
        if (t.status == TaskStatus::done) {
            rv.task_segment = -1;
            if (rv.activity == Activity::working) rv.activity = Activity::deciding;
        } else {
            t.status = TaskStatus::assigned;
            t.holder = rv.id;
        }
    }
    clear_run(field, obs.now, 0);
    const auto n = robots_.views.size();
    const Tick hop = static_cast<Tick>(info_.move_steps) * kTicksPerStep;
    for (std::size_t i = 0; i < n; ++i) {
        RobotView& rv = robots_.views[i];
        const int r = static_cast<int>(i);
        switch (rv.activity) {
            case Activity::moving:
                schedule_.queue.push(std::max(schedule_.now, rv.since + hop), EventType::hop_arrive,
                                     r);
                break;
            case Activity::working: {
                const Tick load =
                    static_cast<Tick>(
                        tasks_.field.load[static_cast<std::size_t>(rv.task_segment)]) *
                    kTicksPerStep;
                schedule_.queue.push(std::max(schedule_.now + 1, rv.work_started + load),
                                     EventType::task_complete, r, rv.task_segment);
                break;
            }
            case Activity::paused: {
                schedule_.pause_since[i] =
                    schedule_.now;  // waiting is counted from the copy's start
                ++schedule_.paused_count;
                const int p = std::clamp(rv.position, 0, info_.segments);
                schedule_.pause_next[i] = schedule_.pause_head[static_cast<std::size_t>(p)];
                schedule_.pause_head[static_cast<std::size_t>(p)] = r;
                break;
            }
            case Activity::holding:  // the rest of its step, as hold() counts a whole one
                counters_.hold_ticks += std::max<Tick>(0, rv.since + kTicksPerStep - schedule_.now);
                schedule_.queue.push(std::max(schedule_.now, rv.since + kTicksPerStep),
                                     EventType::hold_end, r);
                break;
            case Activity::deciding:
                schedule_.fresh_deciders.push_back(r);
                schedule_round();
                break;
            case Activity::finished:
                ++robots_.finished;
                break;
            case Activity::failed:  // for good: a sandbox does not know of repairs
                break;
        }
    }
    if (robots_.alive < static_cast<int>(n)) {
        lose_unreachable(-1);
        update_split();
    }
    wake_all_paused();  // a paused robot the observer saw may already be free to go
}

Rejection Simulation::force(int r, const Action& a) {
    if (robots_.views[static_cast<std::size_t>(r)].activity != Activity::deciding)
        return Rejection::out_of_range;
    const Rejection why = check(r, a);
    if (why != Rejection::none) return why;
    commit_decision(r, a);
    return Rejection::none;
}

double Simulation::progress_at(Tick t) const noexcept {
    Tick work = counters_.work_ticks_done;
    for (const RobotView& rv : robots_.views)
        if (rv.activity == Activity::working) work += std::max<Tick>(0, t - rv.work_started);
    return static_cast<double>(counters_.hops_done) + to_steps(work);
}

double Simulation::finish_action(int r, std::span<RobotView> robots,
                                 std::span<TaskView> tasks) const {
    const RobotView& was = robots_.views[static_cast<std::size_t>(r)];
    if (was.activity == Activity::finished || !was.alive()) return 0;
    double rest = std::max(0, was.action_target - was.position);
    if (was.task_segment >= 0) {
        const auto seg = static_cast<std::size_t>(was.task_segment);
        const double load = tasks_.field.load[seg];
        const double worked =
            was.activity == Activity::working ? to_steps(schedule_.now - was.work_started) : 0;
        rest += std::max(0.0, load - worked);
        tasks[seg].status = TaskStatus::done;
        tasks[seg].done_load = static_cast<float>(load);
    }
    RobotView& me = robots[static_cast<std::size_t>(r)];
    me = was;
    me.position = me.hop_target = std::max(was.position, was.action_target);
    me.action_target = me.position;
    me.task_segment = -1;
    me.activity = Activity::deciding;
    return rest;
}

RunResult Simulation::run(Policy& policy, const RunContext& ctx, EventObserver* observer) {
    policy.begin_run(ctx);
    advance(policy, std::numeric_limits<Tick>::max(), observer);
    return counters_.result;
}

bool Simulation::advance(Policy& policy, Tick until, EventObserver* observer) {
    while (!counters_.ended) {
        if (schedule_.queue.empty()) {
            // Every robot holds or waits on another that waits: no event can change that.
            counters_.ended = true;
            counters_.result.status = RunStatus::stalled;
            counters_.result.completion_steps = to_steps(schedule_.now);
            break;
        }
        if (schedule_.queue.top().time > until) {
            schedule_.now =
                std::max(schedule_.now, until);  // time passes even when nothing happens in it
            return true;
        }
        const Event e = schedule_.queue.pop();
        if (!failures_.live_since.empty() && stale(e)) [[unlikely]]
            continue;  // its robot failed since it was scheduled
        if (e.time > counters_.time_cap) {
            counters_.ended = true;
            counters_.result.status = RunStatus::timeout;
            counters_.result.completion_steps = to_steps(schedule_.now);
            break;
        }
        schedule_.now = e.time;
        ++counters_.result.events;
        // The trace covers the physical run (moves, tasks, rounds, decisions), not the
        // protocol's messages: zero-delay, lossless protocols then trace like ideal mode.
        if (e.type != EventType::message_deliver && e.type != EventType::protocol_timer)
            trace(static_cast<std::uint64_t>(e.time),
                  (static_cast<std::uint64_t>(e.type) << 40) ^
                      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(e.robot)) << 20) ^
                      static_cast<std::uint64_t>(static_cast<std::uint32_t>(e.arg)));
        handle(e, policy, observer);
        if (observer) observer->on_event(*this, e);
        finish_if_done();
        if (schedule_.pause) {  // the rounds wait for a decision from outside (RoundKernel::pause)
            schedule_.pause = false;
            return true;
        }
    }
    counters_.result.wait_steps = to_steps(counters_.wait_ticks);
    counters_.result.hold_steps = to_steps(counters_.hold_ticks);
    if (failures_.split) {  // the split under way ends with the run
        close_split();
        failures_.split_since = schedule_.now;
    }
    counters_.result.failure.work_lost_steps = to_steps(failures_.work_lost_ticks);
    counters_.result.failure.split_steps = to_steps(failures_.split_ticks);
    counters_.result.failure.split_max_steps = to_steps(failures_.split_max_ticks);
    rounds_->finish(counters_.result.comm);
    return false;
}

void Simulation::finish_if_done() noexcept {
    // Every task done (or lost) and every robot that still works on the last segment; without
    // failures robots_.alive is n_r and no task is lost. Every robot failed for good: every task not
    // done is lost (lose_unreachable) and none is finished, so the run ends too.
    if (robots_.finished == robots_.alive &&
        counters_.result.tasks_done + counters_.result.failure.tasks_lost == info_.segments &&
        !counters_.ended) {
        counters_.ended = true;
        counters_.result.status =
            counters_.result.failure.tasks_lost > 0 ? RunStatus::failed : RunStatus::ok;
        counters_.result.completion_steps = to_steps(schedule_.now);
    }
}

void Simulation::trace(std::uint64_t a, std::uint64_t b) noexcept {
    // One multiply and a shift per record: order-sensitive, cheap on the hot path.
    std::uint64_t h = (counters_.result.trace_hash ^ a) * 0x9e3779b97f4a7c15ULL;
    h = (h ^ (h >> 29) ^ b) * 0xbf58476d1ce4e5b9ULL;
    counters_.result.trace_hash = h ^ (h >> 32);
}

void Simulation::handle(const Event& e, Policy& policy, EventObserver* observer) {
    const int r = e.robot;
    auto& rv = robots_.views[static_cast<std::size_t>(r < 0 ? 0 : r)];
    switch (e.type) {
        case EventType::task_complete: {
            auto& t = tasks_.views[static_cast<std::size_t>(e.arg)];
            if (t.status == TaskStatus::done) {  // only in a sandbox built from stale knowledge
                rv.task_segment = -1;
                become_free(r);
                break;
            }
            t.status = TaskStatus::done;
            t.done_load = static_cast<float>(tasks_.field.load[static_cast<std::size_t>(e.arg)]);
            counters_.work_ticks_done +=
                static_cast<Tick>(tasks_.field.load[static_cast<std::size_t>(e.arg)]) *
                kTicksPerStep;
            if (!failures_.kept_work.empty())  // the part done before a failure was counted then
                counters_.work_ticks_done -= failures_.kept_work[static_cast<std::size_t>(e.arg)];
            ++counters_.result.tasks_done;
            rv.task_segment = -1;
            become_free(r);
            break;
        }
        case EventType::hop_arrive:
            rv.position = rv.hop_target;
            ++counters_.hops_done;
            if (rv.position < rv.action_target) {
                try_hop(r);
            } else if (rv.task_segment == rv.position) {
                start_task(r);
            } else {
                become_free(r);
            }
            break;
        case EventType::hold_end:
            become_free(r);
            break;
        case EventType::resume:
            schedule_.resume_pending[static_cast<std::size_t>(r)] = 0;
            if (rv.activity == Activity::paused && can_stand(r, rv.position + 1)) {
                counters_.wait_ticks +=
                    schedule_.now - schedule_.pause_since[static_cast<std::size_t>(r)];
                --schedule_.paused_count;
                pause_list_remove(r);
                commit_hop(r);
            }
            break;
        case EventType::decision_round:
            schedule_.round_at = -1;
            // The robots freed since the last round; those freed from now on join the next.
            schedule_.round_deciders.swap(schedule_.fresh_deciders);
            schedule_.fresh_deciders.clear();
            rounds_->start_round(round_kernel(), policy, observer);
            break;
        case EventType::message_deliver:
            rounds_->on_message(round_kernel(), e);
            break;
        case EventType::protocol_timer:
            rounds_->on_timer(round_kernel(), policy, observer);
            break;
        case EventType::robot_fail:
            fail(r);
            break;
        case EventType::robot_repair:
            repair(r);
            break;
    }
}

bool Simulation::can_stand(int r, int x) const noexcept {
    // Only the gap behind the moving robot can grow: the nearest other robot at or behind
    // x - 1 (its previous segment) must be within reach, unless there is none (r is the
    // rear robot). Counted, not searched: O(1) whatever the robot count.
    const int mine = robots_.committed[static_cast<std::size_t>(r)];
    const int behind = robots_.committed_at.count(x - 1) - (mine <= x - 1 ? 1 : 0);
    if (behind == 0) return true;
    const int too_far =
        robots_.committed_at.count(x - 1 - info_.reach) - (mine <= x - 1 - info_.reach ? 1 : 0);
    return behind > too_far;
}

Rejection Simulation::local_rejection(int position, const Action& a,
                                      std::span<const TaskView> tasks) const noexcept {
    const int target = position + a.forward;
    if (a.forward < 0 || a.forward > info_.reach || target > info_.segments)
        return Rejection::out_of_range;
    if (a.take_task) {
        if (target == 0) return Rejection::no_task_here;
        if (tasks[static_cast<std::size_t>(target)].status != TaskStatus::free)
            return Rejection::task_not_free;
    }
    return Rejection::none;
}

Rejection Simulation::check(int r, const Action& a) const noexcept {
    const RobotView& me = robots_.views[static_cast<std::size_t>(r)];
    if (const Rejection why = local_rejection(me.position, a, tasks_.views); why != Rejection::none)
        return why;
    const int target = me.position + a.forward;
    // A task nobody holds must stay at or ahead of some robot's destination, or no robot
    // (moving forward only) could ever do it and the run could never end.
    int lowest = tasks_.lowest_free;
    if (a.take_task && target == lowest) {
        ++lowest;
        while (lowest <= info_.segments &&
               tasks_.views[static_cast<std::size_t>(lowest)].status != TaskStatus::free)
            ++lowest;
    }
    if (lowest <= info_.segments && target > lowest) {
        // Someone else's action ends at or behind it?
        const int mine = me.action_target <= lowest ? 1 : 0;
        if (robots_.target_at.count(lowest) - mine == 0) return Rejection::abandons_task;
    }
    return Rejection::none;
}

void Simulation::schedule_round() {
    // Rounds do not overlap: robots freed during a protocol round join the next, which its
    // rounds hold back until one tick after the last decision of the current one.
    const Tick at = std::max(schedule_.now, schedule_.round_floor);
    if (schedule_.round_at == at) return;
    schedule_.round_at = at;
    schedule_.queue.push(at, EventType::decision_round);
}

void Simulation::become_free(int r) {
    RobotView& rv = robots_.views[static_cast<std::size_t>(r)];
    robots_.target_at.move(rv.action_target, rv.position);
    rv.action_target = rv.position;
    if (rv.position == info_.segments &&
        tasks_.views[static_cast<std::size_t>(info_.segments)].status != TaskStatus::free) {
        if (rv.activity != Activity::finished) ++robots_.finished;
        rv.activity = Activity::finished;
        return;
    }
    rv.activity = Activity::deciding;
    rv.since = schedule_.now;
    schedule_.fresh_deciders.push_back(r);
    schedule_round();
}

Action Simulation::decide(int r, const Observation& obs, Policy& policy, EventObserver* observer) {
    proposals_.clear();
    policy.rank(obs, proposals_);
    const Action* chosen = nullptr;
    for (const Action& a : proposals_) {
        const Rejection why = check(r, a);  // always against the true state
        if (why == Rejection::none) {
            chosen = &a;
            break;
        }
        ++counters_.result.invalid_actions;
        ++counters_.result.rejections[static_cast<std::size_t>(why)];
    }
    const Action act = chosen ? *chosen : Action{0, false};
    commit_decision(r, act);
    if (observer) observer->on_decision(*this, r, act);
    return act;
}

void Simulation::commit_decision(int r, const Action& a) {
    trace(0xdecull ^ static_cast<std::uint64_t>(r), static_cast<std::uint64_t>(a.index()));
    ++counters_.result.decisions;
    apply(r, a);
}

void Simulation::apply(int r, const Action& a) {
    RobotView& rv = robots_.views[static_cast<std::size_t>(r)];
    const int target = rv.position + a.forward;
    robots_.target_at.move(rv.action_target, target);
    rv.action_target = target;
    if (a.take_task) {
        TaskView& t = tasks_.views[static_cast<std::size_t>(target)];
        t.status = TaskStatus::assigned;
        t.holder = r;
        rv.task_segment = target;
        tasks_.skip_to_free(info_.segments);
    }
    if (a.forward > 0) {
        try_hop(r);
    } else if (a.take_task) {
        start_task(r);
    } else {
        hold(r);
    }
}

void Simulation::try_hop(int r) {
    RobotView& rv = robots_.views[static_cast<std::size_t>(r)];
    if (can_stand(r, rv.position + 1)) {
        commit_hop(r);
    } else {
        rv.activity = Activity::paused;  // §IV-C: "its current action is paused"
        rv.since = schedule_.now;
        schedule_.pause_since[static_cast<std::size_t>(r)] = schedule_.now;
        ++schedule_.paused_count;
        schedule_.pause_next[static_cast<std::size_t>(r)] =
            schedule_.pause_head[static_cast<std::size_t>(rv.position)];
        schedule_.pause_head[static_cast<std::size_t>(rv.position)] = r;
    }
}

void Simulation::commit_hop(int r) {
    RobotView& rv = robots_.views[static_cast<std::size_t>(r)];
    rv.activity = Activity::moving;
    rv.since = schedule_.now;
    rv.hop_target = rv.position + 1;
    if (robots_.committed[static_cast<std::size_t>(r)] == rv.position)
        robots_.committed_at.step(rv.position);  // the usual case: one segment on
    else
        robots_.committed_at.move(robots_.committed[static_cast<std::size_t>(r)], rv.hop_target);
    robots_.committed[static_cast<std::size_t>(r)] = rv.hop_target;
    schedule_.queue.push(schedule_.now + static_cast<Tick>(info_.move_steps) * kTicksPerStep,
                         EventType::hop_arrive, r);
    wake_paused(rv.hop_target);  // a committed position moved forward: a robot ahead may now go on
    if (failures_.split) [[unlikely]]
        update_split();  // only a move can close a split (docs/model.md)
}

void Simulation::wake_paused(int c) {
    if (schedule_.paused_count == 0) return;
    // Only a robot paused on p with p + 1 - k <= c <= p can be unblocked by a robot newly
    // committed to c: it must land behind the paused robot and within reach. Those are on
    // the pause lists of segments c .. c + k - 1; they are woken in id order.
    schedule_.wake.clear();
    const int last = std::min(c + info_.reach - 1, info_.segments);
    for (int p = std::max(c, 0); p <= last; ++p)
        for (int j = schedule_.pause_head[static_cast<std::size_t>(p)]; j >= 0;
             j = schedule_.pause_next[static_cast<std::size_t>(j)])
            schedule_.wake.push_back(j);
    if (schedule_.wake.empty()) return;
    std::sort(schedule_.wake.begin(), schedule_.wake.end());
    for (int j : schedule_.wake) {
        const RobotView& o = robots_.views[static_cast<std::size_t>(j)];
        if (!schedule_.resume_pending[static_cast<std::size_t>(j)] &&
            can_stand(j, o.position + 1)) {
            schedule_.resume_pending[static_cast<std::size_t>(j)] = 1;
            schedule_.queue.push(schedule_.now, EventType::resume, j);
        }
    }
}

void Simulation::pause_list_remove(int r) noexcept {
    const int p =
        std::clamp(robots_.views[static_cast<std::size_t>(r)].position, 0, info_.segments);
    int* link = &schedule_.pause_head[static_cast<std::size_t>(p)];
    while (*link >= 0 && *link != r) link = &schedule_.pause_next[static_cast<std::size_t>(*link)];
    if (*link == r) *link = schedule_.pause_next[static_cast<std::size_t>(r)];
    schedule_.pause_next[static_cast<std::size_t>(r)] = -1;
}

void Simulation::start_task(int r) {
    RobotView& rv = robots_.views[static_cast<std::size_t>(r)];
    rv.activity = Activity::working;
    rv.work_started = rv.since = schedule_.now;
    Tick load =
        static_cast<Tick>(tasks_.field.load[static_cast<std::size_t>(rv.position)]) * kTicksPerStep;
    if (!failures_.kept_work.empty())  // failure_work = kept: the rest of a released task
        load -= failures_.kept_work[static_cast<std::size_t>(rv.position)];
    schedule_.queue.push(schedule_.now + load, EventType::task_complete, r, rv.position);
}

void Simulation::hold(int r) {
    RobotView& rv = robots_.views[static_cast<std::size_t>(r)];
    rv.activity = Activity::holding;
    rv.since = schedule_.now;
    counters_.hold_ticks += kTicksPerStep;
    schedule_.queue.push(schedule_.now + kTicksPerStep, EventType::hold_end, r);
}

void Simulation::future_key(std::vector<std::int64_t>& out) const {
    // Each part keys its share (core/kernel/run_state.hpp); the counters and the failures
    // are left out (no rule reads the counters; a keyed run has no failures).
    robots_.key(out, schedule_.now);
    tasks_.key(out);
    schedule_.key(out);
}

}  // namespace seqalloc
