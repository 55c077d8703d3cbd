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
// The state is plain values (vectors and PODs) in named parts (core/kernel/run_state.hpp:
// tasks, robots, schedule, counters, failures; each clears itself and keys its share of
// future_key) plus the rounds, which copy deeply, so a Simulation copies cheaply: the rollout
// policy clones one as its lookahead model (docs/rollout.md). The rounds see the state
// through round_kernel() only. RunResult is in core/kernel/run_result.hpp.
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
#include "core/kernel/run_result.hpp"
#include "core/kernel/run_state.hpp"
#include "core/kernel/task_field.hpp"
#include "core/world/comm/comm_config.hpp"
#include "core/world/failure_config.hpp"
#include "seqalloc/observation.hpp"
#include "seqalloc/policy.hpp"

namespace seqalloc {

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

class Simulation : private RoundControl, private RunState {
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
    bool ended() const noexcept { return counters_.ended; }
    // The figures so far; final (those of run()) once ended().
    const RunResult& result() const noexcept { return counters_.result; }
    // The run's decision rounds (set by start() or restore()): a run driven decision by
    // decision steps them through NextDecision (core/kernel/next_decision.hpp).
    DecisionRounds& rounds() const noexcept { return *rounds_.operator->(); }

    // Read access for observers, tests and the result store.
    const ScenarioInfo& info() const noexcept { return info_; }
    Tick now() const noexcept { return schedule_.now; }
    const std::vector<RobotView>& robots() const noexcept { return robots_.views; }
    const std::vector<TaskView>& tasks() const noexcept { return tasks_.views; }
    const TaskField& field() const noexcept { return tasks_.field; }

    // The connectivity rule: could robot r stand on segment x (its next hop) without
    // opening a gap of more than k segments behind it, given the others' committed
    // positions? Robots mid-hop count at their destination.
    bool can_stand(int r, int x) const noexcept;

    // Why `a` would be refused for robot r now (Rejection::none when valid).
    Rejection check(int r, const Action& a) const noexcept;
    // The rules of check() that need only the decider's position and the task status
    // (also used on what a robot knows, to estimate a missing action).
    Rejection local_rejection(int position, const Action& a,
                              std::span<const TaskView> tasks) const noexcept;

    // Robot r (deciding now) ranks with `policy` on `obs`; the first action valid against the
    // true state is applied (a hold when none is), refusals counted. A decision round's
    // decision (RoundKernel::decide). Returns the action applied.
    Action decide(int r, const Observation& obs, Policy& policy, EventObserver* observer);

    // The decision rounds' narrow view of this run (core/kernel/decision_rounds.hpp): the
    // parts of the state they may read or write, nothing else. It holds references: make one
    // per call.
    RoundKernel round_kernel() noexcept;

    bool resume_pending(int r) const noexcept {
        return schedule_.resume_pending[static_cast<std::size_t>(r)] != 0;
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

    Tick time_cap() const noexcept { return counters_.time_cap; }
    void set_time_cap(Tick cap) noexcept { counters_.time_cap = cap; }

private:
    void partition(double p0) override;  // RunContext::rounds (the run's rounds)

    // Every robot at segment 0, every task free; `failure_events` pending from the start.
    void reset(const TaskField& field, std::size_t failure_events = 0);
    // Counters, queue (sized for one event per robot plus `failure_events`), derived state.
    void clear_run(const TaskField& field, Tick start, std::size_t failure_events);
    void handle(const Event& e, Policy& policy, EventObserver* observer);
    void commit_decision(int r, const Action& a);  // trace it, count it, apply it
    void apply(int r, const Action& a);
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
    void close_split() noexcept;  // a split ends now: its time into the figures
    int gone() const noexcept { return info_.segments + 1; }  // a position counted nowhere

    // The run's state is the parts of the RunState base (core/kernel/run_state.hpp: tasks_,
    // robots_, schedule_, counters_, failures_): each clears itself in clear_run() and keys its
    // share in future_key(); all of them are values, so a copy goes on alike.
    ScenarioInfo info_;
    Rng partition_rng_;  // the run's `partition` stream (RoundControl::partition)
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
