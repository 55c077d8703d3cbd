#include "core/kernel/lower_bounds.hpp"

#include <algorithm>

namespace seqalloc {

LowerBounds lower_bounds(const ScenarioInfo& s) {
    LowerBounds b;
    b.high_tasks = s.segments / s.high_every;  // segments i with i % l_sens == 0
    b.low_tasks = s.segments - b.high_tasks;
    const double n_r = s.robots;
    const double n_l = s.move_steps;
    const double k = s.reach;  // l_wc / l_seg
    // eq. (2): E(Σ m_i) = (1 - p)(n_sl μ_l + n_sh μ_h) + n_s p μ_lek
    b.expected_load = (1.0 - s.p_leak) * (b.low_tasks * s.mu_low + b.high_tasks * s.mu_high) +
                      s.segments * s.p_leak * s.mu_leak;
    const double travel = s.segments * n_l;  // n_s n_l
    b.ideal = b.expected_load / n_r + travel;
    // eq. (4): ξ^greedy >= n_sh [μ_h - 2(k - 1)(n_l + μ_l/(n_r - 1)) - n_l], clipped at 0
    b.xi_greedy = std::max(
        0.0, b.high_tasks * (s.mu_high - 2.0 * (k - 1.0) * (n_l + s.mu_low / (n_r - 1.0)) - n_l));
    // eq. (14): ξ^dqn >= n_sh [μ_h - 2(k - 1)(n_l + μ_l/2) - n_l], clipped at 0
    b.xi_dqn =
        std::max(0.0, b.high_tasks * (s.mu_high - 2.0 * (k - 1.0) * (n_l + s.mu_low / 2.0) - n_l));
    // eq. (3) prints n_s in the denominator; the paper's own figures (889.0 for case 1) need n_r.
    b.greedy = (b.expected_load + b.xi_greedy) / n_r + travel;
    b.dqn = (b.expected_load + b.xi_dqn) / n_r + travel;  // eq. (13)
    return b;
}

}  // namespace seqalloc
