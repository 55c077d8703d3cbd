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
    rounds_ = make_rounds(setup.comm, RoundKernel(*this), setup.seed, setup.run, setup.estimator,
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
    field_ = field;
    const auto n = robots_.size();
    committed_.resize(n);
    wake_.resize(n);
    alive_ = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const bool alive = robots_[i].alive();  // a failed robot counts nowhere (docs/model.md)
        alive_ += alive ? 1 : 0;
        committed_[i] = alive ? robots_[i].hop_target : gone();
        wake_[i] = alive ? robots_[i].action_target : gone();
    }
    committed_at_.build(committed_, info_.segments);
    target_at_.build(wake_, info_.segments);
    failure_plan_ = FailurePlan{};  // start() sets the run's; a restored sandbox has none
    failure_rng_.clear();
    live_since_.clear();
    kept_work_.clear();
    split_ = false;
    split_since_ = split_ticks_ = split_max_ticks_ = work_lost_ticks_ = 0;
    pause_head_.assign(static_cast<std::size_t>(info_.segments) + 1, -1);
    pause_next_.assign(n, -1);
    fresh_deciders_.clear();
    round_deciders_.clear();
    pause_since_.assign(n, 0);
    resume_pending_.assign(n, 0);
    // Pending events: about one per robot (the queue's layout follows).
    queue_.clear(n + 2 + failure_events);
    now_ = start;
    round_at_ = -1;
    round_floor_ = 0;
    wait_ticks_ = hold_ticks_ = 0;
    paused_count_ = finished_count_ = 0;
    hops_done_ = 0;
    work_ticks_done_ = 0;
    ended_ = false;
    result_ = RunResult{};
    result_.total_load = field_.total();
    result_.trace_hash = 0xcbf29ce484222325ULL;
    for (std::size_t s = 1; s < tasks_.size(); ++s) {  // a restored sandbox's, so far
        result_.tasks_done += tasks_[s].status == TaskStatus::done;
        result_.failure.tasks_lost += tasks_[s].status == TaskStatus::lost;
    }
    lowest_free_ = 1;
    skip_to_free();
    // A generous cap: ten times one robot doing every task and walking the whole line
    // (saturated: extreme but valid inputs must not overflow the tick type).
    const double cap_steps =
        10.0 * (static_cast<double>(result_.total_load) +
                static_cast<double>(info_.segments) * info_.move_steps + 100.0);
    const double max_ticks = static_cast<double>(std::numeric_limits<Tick>::max() / 4);
    time_cap_ = cap_steps * kTicksPerStep >= max_ticks - static_cast<double>(start)
                    ? static_cast<Tick>(max_ticks)
                    : start + static_cast<Tick>(cap_steps) * kTicksPerStep;
}

void Simulation::reset(const TaskField& field, std::size_t failure_events) {
    const auto n = static_cast<std::size_t>(info_.robots);
    robots_.assign(n, RobotView{});
    for (std::size_t i = 0; i < n; ++i) robots_[i].id = static_cast<int>(i);
    tasks_.assign(static_cast<std::size_t>(info_.segments) + 1, TaskView{});
    tasks_[0].status = TaskStatus::done;  // segment 0 is the start: no task
    clear_run(field, 0, failure_events);
    for (std::size_t i = 0; i < n; ++i) become_free(static_cast<int>(i));
}

void Simulation::restore(const Observation& obs, const TaskField& field,
                         std::unique_ptr<DecisionRounds> rounds) {
    rounds_ = std::move(rounds);
    robots_.assign(obs.robots.begin(), obs.robots.end());
    tasks_.assign(obs.tasks.begin(), obs.tasks.end());
    // With a protocol the Observation may pair an old robot state with newer task status:
    // make them agree, so no task is done twice and none is held by nobody.
    for (RobotView& rv : robots_) {
        if (rv.task_segment < 1 || rv.task_segment > info_.segments) {
            rv.task_segment = -1;
            if (rv.activity == Activity::working) rv.activity = Activity::deciding;
            continue;
        }
        TaskView& t = tasks_[static_cast<std::size_t>(rv.task_segment)];
        if (t.status == TaskStatus::done) {
            rv.task_segment = -1;
            if (rv.activity == Activity::working) rv.activity = Activity::deciding;
        } else {
            t.status = TaskStatus::assigned;
            t.holder = rv.id;
        }
    }
    clear_run(field, obs.now, 0);
    const auto n = robots_.size();
    const Tick hop = static_cast<Tick>(info_.move_steps) * kTicksPerStep;
    for (std::size_t i = 0; i < n; ++i) {
        RobotView& rv = robots_[i];
        const int r = static_cast<int>(i);
        switch (rv.activity) {
            case Activity::moving:
                queue_.push(std::max(now_, rv.since + hop), EventType::hop_arrive, r);
                break;
            case Activity::working: {
                const Tick load =
                    static_cast<Tick>(field_.load[static_cast<std::size_t>(rv.task_segment)]) *
                    kTicksPerStep;
                queue_.push(std::max(now_ + 1, rv.work_started + load), EventType::task_complete, r,
                            rv.task_segment);
                break;
            }
            case Activity::paused: {
                pause_since_[i] = now_;  // waiting is counted from the copy's start
                ++paused_count_;
                const int p = std::clamp(rv.position, 0, info_.segments);
                pause_next_[i] = pause_head_[static_cast<std::size_t>(p)];
                pause_head_[static_cast<std::size_t>(p)] = r;
                break;
            }
            case Activity::holding:  // the rest of its step, as hold() counts a whole one
                hold_ticks_ += std::max<Tick>(0, rv.since + kTicksPerStep - now_);
                queue_.push(std::max(now_, rv.since + kTicksPerStep), EventType::hold_end, r);
                break;
            case Activity::deciding:
                fresh_deciders_.push_back(r);
                schedule_round();
                break;
            case Activity::finished:
                ++finished_count_;
                break;
            case Activity::failed:  // for good: a sandbox does not know of repairs
                break;
        }
    }
    if (alive_ < static_cast<int>(n)) {
        lose_unreachable(-1);
        update_split();
    }
    wake_all_paused();  // a paused robot the observer saw may already be free to go
}

Rejection Simulation::force(int r, const Action& a) {
    if (robots_[static_cast<std::size_t>(r)].activity != Activity::deciding)
        return Rejection::out_of_range;
    const Rejection why = check(r, a);
    if (why != Rejection::none) return why;
    commit_decision(r, a);
    return Rejection::none;
}

double Simulation::progress_at(Tick t) const noexcept {
    Tick work = work_ticks_done_;
    for (const RobotView& rv : robots_)
        if (rv.activity == Activity::working) work += std::max<Tick>(0, t - rv.work_started);
    return static_cast<double>(hops_done_) + to_steps(work);
}

double Simulation::finish_action(int r, std::span<RobotView> robots,
                                 std::span<TaskView> tasks) const {
    const RobotView& was = robots_[static_cast<std::size_t>(r)];
    if (was.activity == Activity::finished || !was.alive()) return 0;
    double rest = std::max(0, was.action_target - was.position);
    if (was.task_segment >= 0) {
        const auto seg = static_cast<std::size_t>(was.task_segment);
        const double load = field_.load[seg];
        const double worked =
            was.activity == Activity::working ? to_steps(now_ - was.work_started) : 0;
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
    return result_;
}

bool Simulation::advance(Policy& policy, Tick until, EventObserver* observer) {
    while (!ended_) {
        if (queue_.empty()) {
            // Every robot holds or waits on another that waits: no event can change that.
            ended_ = true;
            result_.status = RunStatus::stalled;
            result_.completion_steps = to_steps(now_);
            break;
        }
        if (queue_.top().time > until) {
            now_ = std::max(now_, until);  // time passes even when nothing happens in it
            return true;
        }
        const Event e = queue_.pop();
        if (!live_since_.empty() && stale(e)) [[unlikely]]
            continue;  // its robot failed since it was scheduled
        if (e.time > time_cap_) {
            ended_ = true;
            result_.status = RunStatus::timeout;
            result_.completion_steps = to_steps(now_);
            break;
        }
        now_ = e.time;
        ++result_.events;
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
        if (pause_) {  // the rounds wait for a decision from outside (RoundKernel::pause)
            pause_ = false;
            return true;
        }
    }
    result_.wait_steps = to_steps(wait_ticks_);
    result_.hold_steps = to_steps(hold_ticks_);
    if (split_) {  // the split under way ends with the run
        close_split();
        split_since_ = now_;
    }
    result_.failure.work_lost_steps = to_steps(work_lost_ticks_);
    result_.failure.split_steps = to_steps(split_ticks_);
    result_.failure.split_max_steps = to_steps(split_max_ticks_);
    rounds_->finish(result_.comm);
    return false;
}

void Simulation::finish_if_done() noexcept {
    // Every task done (or lost) and every robot that still works on the last segment; without
    // failures alive_ is n_r and no task is lost. Every robot failed for good: every task not
    // done is lost (lose_unreachable) and none is finished, so the run ends too.
    if (finished_count_ == alive_ &&
        result_.tasks_done + result_.failure.tasks_lost == info_.segments && !ended_) {
        ended_ = true;
        result_.status = result_.failure.tasks_lost > 0 ? RunStatus::failed : RunStatus::ok;
        result_.completion_steps = to_steps(now_);
    }
}

void Simulation::skip_to_free() noexcept {
    while (lowest_free_ <= info_.segments &&
           tasks_[static_cast<std::size_t>(lowest_free_)].status != TaskStatus::free)
        ++lowest_free_;
}

void Simulation::trace(std::uint64_t a, std::uint64_t b) noexcept {
    // One multiply and a shift per record: order-sensitive, cheap on the hot path.
    std::uint64_t h = (result_.trace_hash ^ a) * 0x9e3779b97f4a7c15ULL;
    h = (h ^ (h >> 29) ^ b) * 0xbf58476d1ce4e5b9ULL;
    result_.trace_hash = h ^ (h >> 32);
}

void Simulation::handle(const Event& e, Policy& policy, EventObserver* observer) {
    const int r = e.robot;
    auto& rv = robots_[static_cast<std::size_t>(r < 0 ? 0 : r)];
    switch (e.type) {
        case EventType::task_complete: {
            auto& t = tasks_[static_cast<std::size_t>(e.arg)];
            if (t.status == TaskStatus::done) {  // only in a sandbox built from stale knowledge
                rv.task_segment = -1;
                become_free(r);
                break;
            }
            t.status = TaskStatus::done;
            t.done_load = static_cast<float>(field_.load[static_cast<std::size_t>(e.arg)]);
            work_ticks_done_ +=
                static_cast<Tick>(field_.load[static_cast<std::size_t>(e.arg)]) * kTicksPerStep;
            if (!kept_work_.empty())  // the part done before a failure was counted then
                work_ticks_done_ -= kept_work_[static_cast<std::size_t>(e.arg)];
            ++result_.tasks_done;
            rv.task_segment = -1;
            become_free(r);
            break;
        }
        case EventType::hop_arrive:
            rv.position = rv.hop_target;
            ++hops_done_;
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
            resume_pending_[static_cast<std::size_t>(r)] = 0;
            if (rv.activity == Activity::paused && can_stand(r, rv.position + 1)) {
                wait_ticks_ += now_ - pause_since_[static_cast<std::size_t>(r)];
                --paused_count_;
                pause_list_remove(r);
                commit_hop(r);
            }
            break;
        case EventType::decision_round:
            round_at_ = -1;
            // The robots freed since the last round; those freed from now on join the next.
            round_deciders_.swap(fresh_deciders_);
            fresh_deciders_.clear();
            rounds_->start_round(RoundKernel(*this), policy, observer);
            break;
        case EventType::message_deliver:
            rounds_->on_message(RoundKernel(*this), e);
            break;
        case EventType::protocol_timer:
            rounds_->on_timer(RoundKernel(*this), policy, observer);
            break;
        case EventType::robot_fail:
            fail(r);
            break;
        case EventType::robot_repair:
            repair(r);
            break;
    }
}

void Simulation::AtOrBelow::build(std::span<const int> values, int segments) {
    top_ = segments < 0 ? 0 : segments;
    le_.assign(static_cast<std::size_t>(top_) + 1, 0);
    for (int v : values)
        if (v <= top_) ++le_[static_cast<std::size_t>(v < 0 ? 0 : v)];
    for (std::size_t x = 1; x < le_.size(); ++x) le_[x] += le_[x - 1];
}

bool Simulation::can_stand(int r, int x) const noexcept {
    // Only the gap behind the moving robot can grow: the nearest other robot at or behind
    // x - 1 (its previous segment) must be within reach, unless there is none (r is the
    // rear robot). Counted, not searched: O(1) whatever the robot count.
    const int mine = committed_[static_cast<std::size_t>(r)];
    const int behind = committed_at_.count(x - 1) - (mine <= x - 1 ? 1 : 0);
    if (behind == 0) return true;
    const int too_far =
        committed_at_.count(x - 1 - info_.reach) - (mine <= x - 1 - info_.reach ? 1 : 0);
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
    const RobotView& me = robots_[static_cast<std::size_t>(r)];
    if (const Rejection why = local_rejection(me.position, a, tasks_); why != Rejection::none)
        return why;
    const int target = me.position + a.forward;
    // A task nobody holds must stay at or ahead of some robot's destination, or no robot
    // (moving forward only) could ever do it and the run could never end.
    int lowest = lowest_free_;
    if (a.take_task && target == lowest) {
        ++lowest;
        while (lowest <= info_.segments &&
               tasks_[static_cast<std::size_t>(lowest)].status != TaskStatus::free)
            ++lowest;
    }
    if (lowest <= info_.segments && target > lowest) {
        // Someone else's action ends at or behind it?
        const int mine = me.action_target <= lowest ? 1 : 0;
        if (target_at_.count(lowest) - mine == 0) return Rejection::abandons_task;
    }
    return Rejection::none;
}

void Simulation::schedule_round() {
    // Rounds do not overlap: robots freed during a protocol round join the next, which its
    // rounds hold back until one tick after the last decision of the current one.
    const Tick at = std::max(now_, round_floor_);
    if (round_at_ == at) return;
    round_at_ = at;
    queue_.push(at, EventType::decision_round);
}

void Simulation::become_free(int r) {
    RobotView& rv = robots_[static_cast<std::size_t>(r)];
    target_at_.move(rv.action_target, rv.position);
    rv.action_target = rv.position;
    if (rv.position == info_.segments &&
        tasks_[static_cast<std::size_t>(info_.segments)].status != TaskStatus::free) {
        if (rv.activity != Activity::finished) ++finished_count_;
        rv.activity = Activity::finished;
        return;
    }
    rv.activity = Activity::deciding;
    rv.since = now_;
    fresh_deciders_.push_back(r);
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
        ++result_.invalid_actions;
        ++result_.rejections[static_cast<std::size_t>(why)];
    }
    const Action act = chosen ? *chosen : Action{0, false};
    commit_decision(r, act);
    if (observer) observer->on_decision(*this, r, act);
    return act;
}

void Simulation::commit_decision(int r, const Action& a) {
    trace(0xdecull ^ static_cast<std::uint64_t>(r), static_cast<std::uint64_t>(a.index()));
    ++result_.decisions;
    apply(r, a);
}

void Simulation::apply(int r, const Action& a) {
    RobotView& rv = robots_[static_cast<std::size_t>(r)];
    const int target = rv.position + a.forward;
    target_at_.move(rv.action_target, target);
    rv.action_target = target;
    if (a.take_task) {
        TaskView& t = tasks_[static_cast<std::size_t>(target)];
        t.status = TaskStatus::assigned;
        t.holder = r;
        rv.task_segment = target;
        skip_to_free();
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
    RobotView& rv = robots_[static_cast<std::size_t>(r)];
    if (can_stand(r, rv.position + 1)) {
        commit_hop(r);
    } else {
        rv.activity = Activity::paused;  // §IV-C: "its current action is paused"
        rv.since = now_;
        pause_since_[static_cast<std::size_t>(r)] = now_;
        ++paused_count_;
        pause_next_[static_cast<std::size_t>(r)] =
            pause_head_[static_cast<std::size_t>(rv.position)];
        pause_head_[static_cast<std::size_t>(rv.position)] = r;
    }
}

void Simulation::commit_hop(int r) {
    RobotView& rv = robots_[static_cast<std::size_t>(r)];
    rv.activity = Activity::moving;
    rv.since = now_;
    rv.hop_target = rv.position + 1;
    if (committed_[static_cast<std::size_t>(r)] == rv.position)
        committed_at_.step(rv.position);  // the usual case: one segment on
    else
        committed_at_.move(committed_[static_cast<std::size_t>(r)], rv.hop_target);
    committed_[static_cast<std::size_t>(r)] = rv.hop_target;
    queue_.push(now_ + static_cast<Tick>(info_.move_steps) * kTicksPerStep, EventType::hop_arrive,
                r);
    wake_paused(rv.hop_target);  // a committed position moved forward: a robot ahead may now go on
    if (split_) [[unlikely]]
        update_split();  // only a move can close a split (docs/model.md)
}

void Simulation::wake_paused(int c) {
    if (paused_count_ == 0) return;
    // Only a robot paused on p with p + 1 - k <= c <= p can be unblocked by a robot newly
    // committed to c: it must land behind the paused robot and within reach. Those are on
    // the pause lists of segments c .. c + k - 1; they are woken in id order.
    wake_.clear();
    const int last = std::min(c + info_.reach - 1, info_.segments);
    for (int p = std::max(c, 0); p <= last; ++p)
        for (int j = pause_head_[static_cast<std::size_t>(p)]; j >= 0;
             j = pause_next_[static_cast<std::size_t>(j)])
            wake_.push_back(j);
    if (wake_.empty()) return;
    std::sort(wake_.begin(), wake_.end());
    for (int j : wake_) {
        const RobotView& o = robots_[static_cast<std::size_t>(j)];
        if (!resume_pending_[static_cast<std::size_t>(j)] && can_stand(j, o.position + 1)) {
            resume_pending_[static_cast<std::size_t>(j)] = 1;
            queue_.push(now_, EventType::resume, j);
        }
    }
}

void Simulation::pause_list_remove(int r) noexcept {
    const int p = std::clamp(robots_[static_cast<std::size_t>(r)].position, 0, info_.segments);
    int* link = &pause_head_[static_cast<std::size_t>(p)];
    while (*link >= 0 && *link != r) link = &pause_next_[static_cast<std::size_t>(*link)];
    if (*link == r) *link = pause_next_[static_cast<std::size_t>(r)];
    pause_next_[static_cast<std::size_t>(r)] = -1;
}

void Simulation::start_task(int r) {
    RobotView& rv = robots_[static_cast<std::size_t>(r)];
    rv.activity = Activity::working;
    rv.work_started = rv.since = now_;
    Tick load =
        static_cast<Tick>(field_.load[static_cast<std::size_t>(rv.position)]) * kTicksPerStep;
    if (!kept_work_.empty())  // failure_work = kept: the rest of a released task
        load -= kept_work_[static_cast<std::size_t>(rv.position)];
    queue_.push(now_ + load, EventType::task_complete, r, rv.position);
}

void Simulation::hold(int r) {
    RobotView& rv = robots_[static_cast<std::size_t>(r)];
    rv.activity = Activity::holding;
    rv.since = now_;
    hold_ticks_ += kTicksPerStep;
    queue_.push(now_ + kTicksPerStep, EventType::hold_end, r);
}

void Simulation::future_key(std::vector<std::int64_t>& out) const {
    // A phase start is read by a rule only while its event is pending (moving: the hop's
    // arrival, working: the completion, holding: the hold's end); elsewhere it only feeds
    // counters and Observations, so it is left out (else equal futures would differ).
    for (const RobotView& rv : robots_) {
        const bool timed = rv.activity == Activity::moving || rv.activity == Activity::working ||
                           rv.activity == Activity::holding;
        out.insert(out.end(), {rv.position, rv.hop_target, rv.action_target, rv.task_segment,
                               static_cast<std::int64_t>(rv.activity),
                               rv.activity == Activity::working ? rv.work_started - now_ : 0,
                               timed ? rv.since - now_ : 0});
    }
    for (const TaskView& t : tasks_)
        out.push_back(static_cast<std::int64_t>(t.status) * 65536 +
                      (t.status == TaskStatus::assigned ? t.holder + 1 : 0));
    for (const std::uint8_t f : resume_pending_) out.push_back(f);
    out.push_back(static_cast<std::int64_t>(fresh_deciders_.size()));
    out.insert(out.end(), fresh_deciders_.begin(), fresh_deciders_.end());
    out.push_back(round_at_ < 0 ? -1 : round_at_ - now_);
    out.push_back(std::max<Tick>(0, round_floor_ - now_));
    const std::span<const Event> pending = queue_.pending();
    out.push_back(static_cast<std::int64_t>(pending.size()));
    const auto emit = [&](std::span<const Event> events) {
        for (const Event& e : events)
            out.insert(out.end(),
                       {e.time - now_, static_cast<std::int64_t>(e.type), e.robot, e.arg});
    };
    if (std::is_sorted(pending.begin(), pending.end(), runs_before)) {  // the few-event layout
        emit(pending);
    } else {
        std::vector<Event> events(pending.begin(), pending.end());
        std::sort(events.begin(), events.end(), runs_before);
        emit(events);
    }
}

}  // namespace seqalloc
