// seqalloc/types.hpp — time, task and robot vocabulary shared by the kernel and policies.
//
// Simulation time is an integer number of ticks; one time step of the paper is
// `kTicksPerStep` ticks, so message delays (finer than a step) need no floating point
// in the event order.
#pragma once
#include <cstdint>

namespace seqalloc {

using Tick = std::int64_t;
inline constexpr Tick kTicksPerStep = 1000;

constexpr double to_steps(Tick t) noexcept {
    return static_cast<double>(t) / static_cast<double>(kTicksPerStep);
}

// What a policy can know about the scenario: the priors, never the realised loads (§II).
struct ScenarioInfo {
    int segments = 300;     // n_s
    int reach = 4;          // k = l_wc / l_seg, eq. (4): segments a robot may move per action
    int move_steps = 1;     // n_l: time steps to move one segment
    int robots = 5;         // n_r
    int high_every = 5;     // l_sens: segment i is high-load when i % l_sens == 0
    double mu_low = 2.0;    // μ_l
    double mu_high = 25.0;  // μ_h
    double mu_leak = 50.0;  // μ_lek
    double p_leak = 0.005;  // p_lek
    double alpha = 0.2;     // σ_i = α μ_i

    bool is_high(int segment) const noexcept { return high_every > 0 && segment % high_every == 0; }
    double base_mean(int segment) const noexcept { return is_high(segment) ? mu_high : mu_low; }
    // Prior expectation of a task's load before it is done: E[m_i] = (1-p)μ_i + p μ_lek.
    double expected_load(int segment) const noexcept {
        return (1.0 - p_leak) * base_mean(segment) + p_leak * mu_leak;
    }
};

// lost: released by a failed robot (or left free) behind every robot that could still do it
// (robots only move forward): nobody can ever do it (docs/model.md, robot failures).
enum class TaskStatus : std::uint8_t { free = 0, assigned = 1, done = 2, lost = 3 };

enum class Activity : std::uint8_t {
    deciding = 0,  // free, waiting for its turn in this decision round
    moving = 1,    // executing the move part of an action
    paused = 2,    // move paused: the next hop would break connectivity (§IV-C)
    working = 3,   // working on a task at its own segment
    holding = 4,   // chose to stay (η1 = 0, η2 = 0) for one time step
    finished = 5,  // at the last segment with nothing left to do there
    failed = 6,    // out of order (a robot failure): does not work, move or relay, and does not
                   // count in the chain; a repair (if any) brings it back where it stopped
};

}  // namespace seqalloc
