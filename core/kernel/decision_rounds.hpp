// core/kernel/decision_rounds.hpp — who decides when, and on what information (internal).
//
// The kernel (core/kernel/simulation.cpp) moves robots and completes tasks; when robots are free
// it fires a decision_round event and hands it to its DecisionRounds, which decides for
// them through the narrow RoundKernel view. Two implementations:
//   ideal_rounds()     every free robot decides at once, rear first, on the true state
//                      (§IV-A, Fig. 3: information simply arrives; decision_rounds.cpp)
//   protocol_rounds()  the information travels as messages of the chain or ALOHA protocol;
//                      message_deliver events bring it, protocol_timer events let each robot
//                      decide on what has been delivered (docs/protocols.md) —
//                      core/kernel/protocol_layer.cpp
//
//   sim.start(field, run_setup(def, run, {.host = &host}));      // picks the rounds of def.comm
//   sandbox.restore(obs, sampled, ideal_rounds());              // a lookahead model: explicit
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/kernel/simulation.hpp"

namespace seqalloc {

// What decision rounds may see and do in the kernel: read the world, apply a decision,
// schedule their own events and keep their counters. The only door from the rounds into
// Simulation's state: it holds references to the parts of it (core/kernel/run_state.hpp) the
// rounds may use, handed out by Simulation::round_kernel(), and reaches nothing else. It holds
// references, so make one per call.
class RoundKernel {
public:
    explicit RoundKernel(Simulation& sim) noexcept : RoundKernel(sim.round_kernel()) {}
    // Simulation::round_kernel() makes one from its parts.
    RoundKernel(Simulation& sim, RunState& state) noexcept : sim_(sim), s_(state) {}

    const ScenarioInfo& info() const noexcept { return sim_.info(); }
    Tick now() const noexcept { return s_.schedule_.now; }
    std::span<const RobotView> robots() const noexcept { return s_.robots_.views; }
    std::span<const TaskView> tasks() const noexcept { return s_.tasks_.views; }
    std::span<const int> committed() const noexcept { return s_.robots_.committed; }
    // The robots that became free (deciding) between the last decision round and this one,
    // any order, possibly some no longer deciding: every robot deciding now that has not
    // decided since it became free is among them.
    std::span<const int> fresh_deciders() const noexcept { return s_.schedule_.round_deciders; }

    // Robot r (deciding now) ranks with `policy` on `obs`; the first action valid against
    // the true state is applied (a hold when none is). Returns the action applied.
    Action decide(int r, const Observation& obs, Policy& policy, EventObserver* observer) {
        return sim_.decide(r, obs, policy, observer);
    }
    // The rules of Simulation::check() that need only a position and a task status.
    Rejection local_rejection(int position, const Action& a,
                              std::span<const TaskView> tasks) const noexcept {
        return sim_.local_rejection(position, a, tasks);
    }

    void schedule(Tick t, EventType type, int robot = -1, int arg = 0) {
        s_.schedule_.queue.push(t, type, robot, arg);
    }
    // No decision round may start before tick t (0: none held back); rounds must not overlap.
    void hold_rounds_until(Tick t) noexcept { s_.schedule_.round_floor = t; }

    // Simulation::advance() returns (true: the run goes on) right after the current event, so
    // that a decision can be taken outside it (a lookahead sandbox's batched decisions).
    void pause() noexcept { s_.schedule_.pause = true; }

    // Robot failures: whether this run has them (RunSetup::failures on; false: no robot ever
    // fails, and the rounds skip every check below). stamp() is a mark of now: robot r has
    // failed or been repaired since it iff changed_since(r, stamp) (event sequence numbers).
    bool failures_on() const noexcept { return s_.failures_.on(); }
    std::uint64_t stamp() const noexcept { return s_.schedule_.queue.next_sequence(); }
    bool changed_since(int r, std::uint64_t stamp) const noexcept {
        return failures_on() && s_.failures_.live_since[static_cast<std::size_t>(r)] > stamp;
    }

    void count_round() noexcept { ++s_.counters_.result.rounds; }
    CommStats& comm() noexcept { return s_.counters_.result.comm; }

private:
    Simulation& sim_;  // its public decide() and local_rejection() only
    RunState& s_;      // the parts above only: nothing of the kernel's private state else
};

inline RoundKernel Simulation::round_kernel() noexcept {
    return RoundKernel(*this, *this);
}

// The groups of partitioned rounds (§V-B, Fig. 14; RoundControl::partition). Each decider of
// a round, rear first, is improving (PIG) with probability p0, else maintaining (PMG): one
// draw per decider from the run's `partition` stream. A maintaining robot opens a new group;
// an improving one joins the group before it (the first decider is in group 0 either way).
struct Partition {
    bool on = false;
    double p0 = 1;
    Rng rng;

    // group[i], maintain[i] for the deciders of a round, rear first (their count).
    void draw(std::size_t deciders, std::vector<int>& group, std::vector<std::uint8_t>& maintain);
};

class DecisionRounds {
public:
    virtual ~DecisionRounds() = default;
    // A deep copy (a copied Simulation goes on with its own rounds, message state included).
    virtual std::unique_ptr<DecisionRounds> clone() const = 0;

    // A decision_round event: the robots deciding now (and not yet in a round) start one.
    virtual void start_round(RoundKernel k, Policy& policy, EventObserver* observer) = 0;
    // The rounds' own events, scheduled by start_round (never in ideal rounds).
    virtual void on_message(RoundKernel k, const Event& e) = 0;
    virtual void on_timer(RoundKernel k, Policy& policy, EventObserver* observer) = 0;
    // The run ended: the figures only known at the end (round latency statistics).
    virtual void finish(CommStats& stats) const = 0;
    // Partition the rounds from the next round on (RoundControl::partition; a round under way
    // keeps its groups); `p` off: unpartitioned.
    virtual void set_partition(const Partition& p) = 0;

    // Stepping: instead of deciding, a round pauses the Simulation (RoundKernel::pause) before
    // each decision with the decider's Observation ready, and goes on when the caller decides
    // it. Drivers (a lookahead sandbox's Host::advance_all, the Python environment, the exact
    // optimum) go through NextDecision (core/kernel/next_decision.hpp): set_stepping,
    // find_pending and decide_pending have no other caller.
    virtual void set_stepping(bool on) noexcept = 0;
    // The next robot of the decisions under way that still decides, its Observation in
    // observation(); false when there is none.
    virtual bool find_pending(RoundKernel k) = 0;
    virtual bool pending() const noexcept = 0;
    virtual int pending_robot() const noexcept = 0;  // -1 when none
    virtual const Observation& observation() const noexcept = 0;
    // The pending robot decides with `policy` (the first action valid against the true state).
    virtual void decide_pending(RoundKernel k, Policy& policy, EventObserver* observer) = 0;
};

// Every robot free at this tick decides now, one after the other, rear first, on the true
// state and the actions already chosen in the round (or, stepping, pauses before each).
class IdealRounds final : public DecisionRounds {
public:
    std::unique_ptr<DecisionRounds> clone() const override;
    void start_round(RoundKernel k, Policy& policy, EventObserver* observer) override;
    void on_message(RoundKernel, const Event&) override {}  // ideal rounds send none
    void on_timer(RoundKernel, Policy&, EventObserver*) override {}
    void finish(CommStats&) const override {}
    void set_partition(const Partition& p) override { asked_ = p; }

    void set_stepping(bool on) noexcept override { stepping_ = on; }
    bool find_pending(RoundKernel k) override;
    bool pending() const noexcept override { return next_ < deciders_.size(); }
    int pending_robot() const noexcept override { return pending() ? deciders_[next_] : -1; }
    const Observation& observation() const noexcept override { return obs_; }
    void decide_pending(RoundKernel k, Policy& policy, EventObserver* observer) override;

private:
    // A decision of the round under way (partitioned rounds hide it from later groups).
    struct Decided {
        int robot = 0;
        int group = 0;
        bool hidden = false;  // from later groups: improving, and it took no task
        RobotView before;     // the robot as it was when the round started
    };
    void partitioned_view(RoundKernel k);

    // Scratch reused across rounds (no allocation in the steady state).
    std::vector<int> deciders_;
    std::vector<Action> earlier_;
    std::size_t next_ = 0;
    Observation obs_;
    bool stepping_ = false;
    // Partitioned rounds: per decider its group and role, the decisions so far, and the
    // view of the current decider (the true state with earlier groups' improving robots that
    // took no task as they were before the round).
    Partition partition_;             // the round's (its stream goes on from round to round)
    std::optional<Partition> asked_;  // set_partition: applies from the next round on
    std::vector<int> group_;
    std::vector<std::uint8_t> maintain_;
    std::vector<Decided> decided_;
    std::size_t hidden_ = 0;  // decided_[0, hidden_) are of earlier groups than the decider's
    int hidden_count_ = 0;    // how many of them are hidden from the decider
    std::vector<Action> view_earlier_;
    std::vector<RobotView> view_robots_;
};

std::unique_ptr<DecisionRounds> ideal_rounds();  // an IdealRounds

// The chain or ALOHA protocol of `config` (mode != ideal) for run `run` of `seed`. Every
// robot starts knowing the world `k` shows now. `estimator` (may be null: the live policy
// estimates) is a second policy instance that estimates an earlier robot's action that did
// not arrive, so the live policy sees only real decisions.
std::unique_ptr<DecisionRounds> protocol_rounds(const comm::CommConfig& config, RoundKernel k,
                                                std::uint64_t seed, std::uint64_t run,
                                                Policy* estimator);

// The rounds of `config`: ideal_rounds() or protocol_rounds(). `previous` (the rounds of
// the run before, may be null) is reused when both are ideal, so a worker running run
// after run keeps its scratch and allocates nothing.
std::unique_ptr<DecisionRounds> make_rounds(const comm::CommConfig& config, RoundKernel k,
                                            std::uint64_t seed, std::uint64_t run,
                                            Policy* estimator,
                                            std::unique_ptr<DecisionRounds> previous);

}  // namespace seqalloc
