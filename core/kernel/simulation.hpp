// core/kernel/simulation.hpp — the discrete-event kernel: one run of robots, tasks and a policy.
//
//   Simulation sim(def.info());
//   TaskField field; field.generate(def.info(), seed, run);
//   const RunContext ctx = sim.start(field, run_setup(def, run, {.host = &host}));
//   RunResult r = sim.run(policy, ctx);     // events until every task is done and
//                                           // every robot stands on segment n_s
//
// Events (core/kernel/event_queue.hpp): a robot reaches a segment, a task completes, a hold
// ends, a paused move resumes, a decision round. Nothing polls: a paused robot is woken
// by the move of the robot that blocks it; idle time is skipped. Who decides when, and
// on what information, is the business of the run's DecisionRounds
// (core/kernel/decision_rounds.hpp): ideal, or a communication protocol; the kernel never
// asks which.
//
// The state is plain values (vectors and PODs) plus the rounds, which copy deeply, so a
// Simulation copies cheaply: the rollout policy clones one as its lookahead model
// (docs/rollout.md).
#pragma once
#include <array>
#include <cassert>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/base/streams.hpp"
#include "core/kernel/event_queue.hpp"
#include "core/kernel/policy_streams.hpp"
#include "core/kernel/task_field.hpp"
#include "core/world/comm/comm_config.hpp"
#include "core/world/failure_config.hpp"
#include "seqalloc/observation.hpp"
#include "seqalloc/policy.hpp"

namespace seqalloc {

// failed: the run can never finish every task: some task is lost (behind every robot that
// could still do it) or every robot failed for good (docs/model.md, robot failures). It ends
// once the robots still working have done what they can.
enum class RunStatus : std::uint8_t { ok = 0, timeout = 1, stalled = 2, failed = 3 };
const char* to_string(RunStatus s) noexcept;

// Communication figures of a run (comm = chain | aloha; all zero in ideal mode).
struct CommStats {
    std::uint64_t rounds = 0;    // protocol decision rounds
    std::uint64_t messages = 0;  // logical messages sent
    std::uint64_t messages_delivered = 0;
    std::uint64_t messages_lost = 0;  // a hop gave up, or no route
    std::uint64_t transmissions = 0;  // every try on every hop
    std::uint64_t collisions = 0;     // ALOHA receptions destroyed by a collision
    std::uint64_t bytes = 0;
    double latency_mean_steps = 0;  // decision round latency
    double latency_p95_steps = 0;
    double protocol_wait_steps = 0;     // robot-steps free but waiting for the protocol
    std::uint64_t stale_decisions = 0;  // decided without some expected state or earlier action
    std::uint64_t estimated_actions =
        0;  // earlier robots' actions that did not arrive, estimated by the policy
};

// Robot-failure figures of a run (all zero without failures, docs/model.md).
struct FailureStats {
    std::uint64_t failures = 0;        // robots that failed (a robot failing twice counts twice)
    std::uint64_t repairs = 0;         // robots that rejoined
    int tasks_lost = 0;                // tasks nobody could do any more (TaskStatus::lost)
    std::uint64_t tasks_released = 0;  // tasks a failed robot held (working or on its way)
    double work_lost_steps = 0;        // task work undone by failures (failure_work = lost)
    std::uint64_t splits = 0;          // times the chain split: a gap of more than k segments
    double split_steps = 0;            // time with the chain split (some gap > k)
    double split_max_steps = 0;        // the longest split
};

struct RunResult {
    RunStatus status = RunStatus::ok;
    double completion_steps =
        0;                  // time at which the last task was done and every robot reached n_s
    double wait_steps = 0;  // robot-steps spent paused by the connectivity rule (measured ξ)
    double hold_steps = 0;  // robot-steps spent holding (η1 = 0, η2 = 0, or no valid action)
    std::uint64_t events = 0;
    std::uint64_t decisions = 0;                // actions applied
    std::uint64_t rounds = 0;                   // decision rounds
    std::uint64_t invalid_actions = 0;          // proposals the engine refused
    std::array<std::uint64_t, 5> rejections{};  // by seqalloc::Rejection
    std::uint64_t trace_hash = 0;               // hash of every event and decision, in order
    int tasks_done = 0;
    long long total_load = 0;  // Σ m_i of the realised field
    CommStats comm;
    FailureStats failure;
};

class DecisionRounds;  // core/kernel/decision_rounds.hpp
class RoundKernel;
class Simulation;

// Called after every event; tests use it to check invariants on every event.
class EventObserver {
public:
    virtual ~EventObserver() = default;
    virtual void on_event(const Simulation& sim, const Event& event) = 0;
    virtual void on_decision(const Simulation& sim, int robot, const Action& action) {
        (void)sim, (void)robot, (void)action;
    }
};

// Everything a numbered run needs besides its task field. A scenario's run gets it from
// run_setup() (core/runtime/run_setup.hpp), which fills it from the scenario, its
// communication and failure plan included; no site fills one by hand (the constructors are
// protected: run_setup()'s RunStart and bare() make one; a test's derived class may on purpose).
struct RunSetup {
    std::uint64_t seed = 0;  // the scenario's seed: the run's streams are (seed, run, purpose)
    std::uint64_t run = 0;
    const Host* host = nullptr;  // RunContext::host (sandboxes, other policies)
    comm::CommConfig
        comm{};  // how decision information travels (ideal by default, docs/protocols.md)
    // Protocol modes: a second instance of the run's policy that estimates an earlier robot's
    // action that did not arrive, so the live policy sees only real decisions (null: the live
    // policy estimates). start() begins it with the run's context.
    Policy* estimator = nullptr;
    // Robot failures (core/world/failure_config.hpp); null or off: none. Read (copied) by start().
    const FailurePlan* failures = nullptr;

    // A run of no scenario (kernel tests on a bare ScenarioInfo): ideal decisions, no host,
    // no estimator, no failures.
    static RunSetup bare(std::uint64_t seed = 0, std::uint64_t run = 0) noexcept {
        RunSetup s;
        s.seed = seed;
        s.run = run;
        return s;
    }

protected:
    RunSetup() = default;
    RunSetup(const RunSetup&) = default;
    RunSetup& operator=(const RunSetup&) = default;
};

class Simulation : private RoundControl {
public:
    // Holds no run until start() or restore() sets one up.
    explicit Simulation(const ScenarioInfo& info);

    // Start run `setup.run`: every robot at segment 0, every task free with the loads of
    // `field`, decision rounds of `setup.comm`. Returns the context to hand to run().
    RunContext start(const TaskField& field, const RunSetup& setup);

    // Rebuild the state an Observation describes (a lookahead model): robots, task
    // status and time from `obs`, loads from `field` (sampled by the caller), pending
    // events re-created from each robot's activity and phase start, decisions taken by
    // `rounds` (a sandbox says which: ideal_rounds()). Counters start at 0.
    void restore(const Observation& obs, const TaskField& field,
                 std::unique_ptr<DecisionRounds> rounds);

    // Apply an action for a robot that is deciding now, as a decision round would.
    Rejection force(int r, const Action& a);

    // Reward progress so far (§IV-C), all robots: segments moved plus task units done,
    // with work under way counted up to time t (>= now()).
    double progress_at(Tick t) const noexcept;
    // Robot r's current action run to its end as the kernel finishes it: returns what it still
    // earns (§IV-C units: the segments still to move, the units of its task, by this run's
    // loads, still to work) and writes into `robots` / `tasks` (views of every robot and task,
    // e.g. copies of robots() and tasks()) robot r free at the action's end, deciding, and its
    // task done. A finished or failed robot earns nothing more: 0, nothing written.
    double finish_action(int r, std::span<RobotView> robots, std::span<TaskView> tasks) const;

    // Run to the end (or the time cap). `ctx` is handed to policy.begin_run first.
    RunResult run(Policy& policy, const RunContext& ctx, EventObserver* observer = nullptr);

    // Process events until the queue is empty, the run ended, or the next event lies
    // after `until`. Returns true while the run goes on. (Used by lookahead sandboxes.)
    bool advance(Policy& policy, Tick until, EventObserver* observer = nullptr);
    bool ended() const noexcept { return ended_; }
    // The figures so far; final (those of run()) once ended().
    const RunResult& result() const noexcept { return result_; }
    // The run's decision rounds (set by start() or restore()): a run driven decision by
    // decision steps them through NextDecision (core/kernel/next_decision.hpp).
    DecisionRounds& rounds() const noexcept { return *rounds_.operator->(); }

    // Read access for observers, tests and the result store.
    const ScenarioInfo& info() const noexcept { return info_; }
    Tick now() const noexcept { return now_; }
    const std::vector<RobotView>& robots() const noexcept { return robots_; }
    const std::vector<TaskView>& tasks() const noexcept { return tasks_; }
    const TaskField& field() const noexcept { return field_; }

    // The connectivity rule: could robot r stand on segment x (its next hop) without
    // opening a gap of more than k segments behind it, given the others' committed
    // positions? Robots mid-hop count at their destination.
    bool can_stand(int r, int x) const noexcept;

    // Why `a` would be refused for robot r now (Rejection::none when valid).
    Rejection check(int r, const Action& a) const noexcept;

    bool resume_pending(int r) const noexcept {
        return resume_pending_[static_cast<std::size_t>(r)] != 0;
    }

    // A lookahead model that expects failures (Sandbox::assume_failures): from now on every
    // live robot fails after an exponential lifetime of mean `mtbf_ticks` drawn from `rng`,
    // for good (failure_work = lost). A sandbox restored from an Observation has none else.
    void assume_failures(double mtbf_ticks, Rng& rng);

    // Everything that determines the rest of the run from now, with times relative to now, as
    // numbers appended to `out`: two Simulations with equal keys (one field, ideal decisions,
    // no failures) go on alike, one shifted in time by the difference of their now(). The robot
    // views (a phase start only where a pending event follows from it), the status of every
    // task and the holder of those assigned, the resume flags, the robots freed since the last
    // round, the pending events in the order they will run. Counters (wait, hold, trace) are
    // left out: no rule reads them. The exact optimum's transposition table (docs/optimum.md).
    void future_key(std::vector<std::int64_t>& out) const;

    Tick time_cap() const noexcept { return time_cap_; }
    void set_time_cap(Tick cap) noexcept { time_cap_ = cap; }

private:
    friend class RoundKernel;  // the rounds' view of the kernel (core/kernel/decision_rounds.hpp)

    void partition(double p0) override;  // RunContext::rounds (the run's rounds)

    // Every robot at segment 0, every task free; `failure_events` pending from the start.
    void reset(const TaskField& field, std::size_t failure_events = 0);
    // Counters, queue (sized for one event per robot plus `failure_events`), derived state.
    void clear_run(const TaskField& field, Tick start, std::size_t failure_events);
    void handle(const Event& e, Policy& policy, EventObserver* observer);
    Action decide(int r, const Observation& obs, Policy& policy, EventObserver* observer);
    void commit_decision(int r, const Action& a);  // trace it, count it, apply it
    void apply(int r, const Action& a);
    // The rules of check() that need only the decider's position and the task status
    // (also used on what a robot knows, to estimate a missing action).
    Rejection local_rejection(int position, const Action& a,
                              std::span<const TaskView> tasks) const noexcept;
    void try_hop(int r);
    void commit_hop(int r);
    void start_task(int r);
    void become_free(int r);
    void hold(int r);
    void wake_paused(int committed_to);
    void pause_list_remove(int r) noexcept;
    void schedule_round();
    void trace(std::uint64_t a, std::uint64_t b) noexcept;
    void finish_if_done() noexcept;
    // Robot failures (docs/model.md, "Robot failures"); none of it runs without a plan.
    void start_failures(const RunSetup& setup);
    void schedule_lifetime(int r);
    bool stale(const Event& e) const noexcept;  // scheduled before its robot's last failure
    void fail(int r);
    void stop_activity(int r);
    void repair(int r);
    void release_task(int r);
    void lose_unreachable(int by);
    void wake_all_paused();
    void update_split();
    void close_split() noexcept;   // a split ends now: its time into the figures
    void skip_to_free() noexcept;  // lowest_free_ on to the next free task (or n_s + 1)
    int gone() const noexcept { return info_.segments + 1; }  // a position counted nowhere

    ScenarioInfo info_;
    TaskField field_;
    std::vector<RobotView> robots_;
    std::vector<TaskView> tasks_;
    std::vector<int> committed_;  // hop_target of every robot, packed for can_stand
    // How many robots have a value at or below a segment, for values that move forward a
    // few segments at a time: a query is O(1), moving one value by d segments O(d). It
    // keeps the per-hop connectivity check and the per-decision "someone behind" check
    // independent of the robot count.
    class AtOrBelow {
    public:
        void build(std::span<const int> values, int segments);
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
    AtOrBelow committed_at_;  // of committed_
    AtOrBelow target_at_;     // of every robot's action_target
    // Paused robots by segment (a list through pause_next_, -1 ends it), so a hop wakes only
    // the robots paused within reach ahead of it.
    std::vector<int> pause_head_;
    std::vector<int> pause_next_;
    std::vector<int> wake_;  // scratch of wake_paused
    // Robots that became free since the last decision round (ideal rounds decide for these).
    std::vector<int> fresh_deciders_;
    std::vector<int> round_deciders_;  // the ones of the round under way
    std::vector<Tick> pause_since_;
    std::vector<std::uint8_t> resume_pending_;
    EventQueue queue_;
    Tick now_ = 0;
    Tick round_at_ = -1;    // tick of the scheduled decision round, -1 when none
    Tick round_floor_ = 0;  // no round before this tick (a protocol round under way)
    Tick time_cap_ = 0;
    Rng partition_rng_;  // the run's `partition` stream (RoundControl::partition)
    Tick wait_ticks_ = 0;
    Tick hold_ticks_ = 0;
    int lowest_free_ = 1;  // lowest segment whose task nobody holds; n_s + 1 when none
    int paused_count_ = 0;
    long long hops_done_ = 0;
    Tick work_ticks_done_ = 0;
    int finished_count_ = 0;
    bool ended_ = false;
    bool pause_ = false;  // RoundKernel::pause(): advance() returns after the current event
    // Robot failures: the run's plan (null: none; sandboxes assume none), a lifetime stream per
    // robot (mtbf), per robot the first event sequence scheduled since its last failure (its
    // older events are dropped), the work kept on released tasks (failure_work = kept). A
    // value, so a copied Simulation (a sandbox's clone) goes on with its own; empty (mtbf 0, no
    // repair, nothing scripted) when the run has none.
    FailurePlan failure_plan_;
    std::vector<Rng> failure_rng_;
    std::vector<std::uint64_t> live_since_;
    std::vector<Tick> kept_work_;
    std::vector<int> live_scratch_;  // update_split()
    int alive_ = 0;       // robots not failed (the run ends when all of them are finished)
    bool split_ = false;  // some gap between consecutive live robots exceeds k
    Tick split_since_ = 0;
    Tick split_ticks_ = 0, split_max_ticks_ = 0, work_lost_ticks_ = 0;
    RunResult result_;
    // Set by start() / restore(). Copying a Simulation copies its rounds deeply (clone()),
    // so a copy goes on exactly as the original would.
    class Rounds {
    public:
        Rounds() noexcept;
        Rounds(const Rounds& other);
        Rounds& operator=(const Rounds& other);
        Rounds(Rounds&&) noexcept;
        Rounds& operator=(Rounds&&) noexcept;
        ~Rounds();
        Rounds& operator=(std::unique_ptr<DecisionRounds> r) noexcept;
        std::unique_ptr<DecisionRounds> take() noexcept;
        DecisionRounds* operator->() const noexcept {
            assert(p_ && "Simulation::start() or restore() first");
            return p_.get();
        }

    private:
        std::unique_ptr<DecisionRounds> p_;
    } rounds_;
    ActionList proposals_;  // scratch of decide() (no allocation in the steady state)
};

// The context of run `run` of seed `seed` on `sim` (Simulation::start makes it): the
// policy's streams are (seed, run, policy) and (seed, run, rollout) through the one-way
// policy_stream (core/kernel/policy_streams.hpp), so run r sees the same numbers whoever runs
// it and no policy can walk back from them to the task field's streams.
inline RunContext run_context(const Simulation& sim, std::uint64_t seed, std::uint64_t run,
                              const Host* host) {
    RunContext ctx;
    ctx.scenario = &sim.info();
    ctx.rng = policy_stream(seed, run, Purpose::policy);
    ctx.sampling_rng = policy_stream(seed, run, Purpose::rollout);
    ctx.host = host;
    return ctx;
}

}  // namespace seqalloc
