// core/kernel/run_result.hpp — the figures of one run (what Simulation::run returns and the
// result store writes), apart from the kernel that produces them.
//
//   RunResult r = sim.run(policy, ctx);   // core/kernel/simulation.hpp
//   db.add_run(campaign, record);         // results/result_store.hpp stores r's figures
#pragma once
#include <array>
#include <cstdint>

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

}  // namespace seqalloc
