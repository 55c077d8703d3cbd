// seqalloc/action.hpp — what a policy proposes: a = (η1, η2) of §IV-C.
//
//   out.push_back({.forward = 2, .take_task = true});  // move 2 segments, do the task there
//   out.push_back({.forward = 0, .take_task = false}); // hold for one time step
//
// A policy returns its actions ranked best first; the engine takes the first valid one.
#pragma once
#include <cstdint>
#include <vector>

namespace seqalloc {

struct Action {
    int forward = 0;         // η1 ∈ {0..k}: segments to move forward
    bool take_task = false;  // η2 ∈ {0,1}: claim and do the task at the destination

    friend bool operator==(const Action&, const Action&) = default;

    // Index in 0..2(k+1)-1, the output layout of a DQN: n_a = 2(k+1).
    int index() const noexcept { return forward * 2 + (take_task ? 1 : 0); }
    static Action from_index(int i) noexcept { return Action{i / 2, (i % 2) == 1}; }
};

using ActionList = std::vector<Action>;

// Why the engine refused a proposal; counted per run.
enum class Rejection : std::uint8_t {
    none = 0,
    out_of_range,   // η1 < 0, η1 > k, or beyond the last segment
    task_not_free,  // η2 = 1 on a task that is done or already assigned
    no_task_here,   // η2 = 1 at segment 0, which holds no task
    abandons_task,  // every robot would end up past a task nobody holds: it could never be done
};

}  // namespace seqalloc
