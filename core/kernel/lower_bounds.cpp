#include "core/kernel/lower_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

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

// ---- The bound with failures (docs/model.md, "A bound with failures") ----------------------

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTolerance = 1e-6;    // time steps: the first crossing is located to this
constexpr int kMaxScanPoints = 4000;   // scan of the repair case, see renewal_bound
constexpr double kMaxFailures = 2000;  // expected failures per robot the repair case handles

// The work of eq. (2): W = E(Σ m_i), L = n_s n_l, n_r.
struct Work {
    double load = 0;
    double travel = 0;
    double robots = 0;
};

// P(a, x) and Q(a, x) = 1 - P(a, x), the regularized incomplete gamma functions, a > 0, x >= 0
// (Numerical Recipes §6.2): the series of P when x < a + 1, the continued fraction of Q
// (modified Lentz) otherwise; the smaller one is computed directly, the other is 1 minus it.
// Both converge in O(sqrt(a)) steps near x = a; std::lgamma keeps the prefactor finite.
struct GammaPQ {
    double p = 0, q = 1;
};

GammaPQ gamma_pq(double a, double x) {
    if (x <= 0) return {0.0, 1.0};
    const double front = std::exp(a * std::log(x) - x - std::lgamma(a));  // x^a e^-x / Γ(a)
    const int max_iter = 1000 + static_cast<int>(50.0 * std::sqrt(a));
    if (x < a + 1.0) {
        double term = 1.0 / a, sum = term;
        for (int n = 1; n < max_iter && term > sum * 1e-17; ++n) {
            term *= x / (a + n);
            sum += term;
        }
        const double p = std::min(1.0, front * sum);
        return {p, 1.0 - p};
    }
    constexpr double tiny = 1e-300;
    double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
    for (int i = 1; i < max_iter; ++i) {
        const double an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if (std::fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (std::fabs(c) < tiny) c = tiny;
        d = 1.0 / d;
        const double del = d * c;
        h *= del;
        if (std::fabs(del - 1.0) < 1e-16) break;
    }
    const double q = std::min(1.0, front * h);
    return {1.0 - q, q};
}

// Pois(n; mu) = e^-mu mu^n / n!.
double poisson_pmf(double n, double mu) {
    if (mu <= 0) return n == 0 ? 1.0 : 0.0;
    return std::exp(n * std::log(mu) - mu - std::lgamma(n + 1.0));
}

// First failure (time steps) of each robot: a scripted failure counts only when the robot is up
// (the first one, or one after the repair of the last: a failure at the very tick of the repair
// finds the robot still down, robot_fail coming before robot_repair at one tick). Sorted per
// robot; ties keep the list order, which does not matter for one robot.
std::vector<std::vector<double>> accepted_failures(const FailurePlan& plan, int robots) {
    std::vector<std::vector<Tick>> at(static_cast<std::size_t>(robots));
    for (const ScriptedFailure& f : plan.scripted)
        at[static_cast<std::size_t>(f.robot)].push_back(f.at);
    std::vector<std::vector<double>> out(at.size());
    for (std::size_t r = 0; r < at.size(); ++r) {
        std::stable_sort(at[r].begin(), at[r].end());
        bool failed = false;
        Tick up_again = 0;  // the tick of the last repair
        for (Tick t : at[r]) {
            if (failed && (plan.repair_ticks == 0 || t <= up_again)) continue;
            failed = true;
            up_again = t + plan.repair_ticks;
            out[r].push_back(to_steps(t));
        }
    }
    return out;
}

// Scripted failures only (no mtbf): a_r(T) and u_r(T) are known exactly. Between consecutive
// failure and repair instants k robots are up, Σ a_r grows with slope k and Σ u_r = k, so the
// smallest T >= L on each piece with Σ a_r(T) >= W + L k follows in closed form.
double scripted_bound(const Work& w, const std::vector<std::vector<double>>& down, double repair) {
    std::vector<std::pair<double, int>> change;  // (time, change of the number of robots up)
    for (const auto& robot : down)
        for (double t : robot) {
            change.emplace_back(t, -1);
            if (repair > 0) change.emplace_back(t + repair, +1);
        }
    std::sort(change.begin(), change.end());
    double from = 0, up_time = 0;  // Σ a_r(from)
    int k = static_cast<int>(w.robots);
    for (std::size_t i = 0;;) {
        const double to = i < change.size() ? change[i].first : kInf;
        const double lo = std::max(from, w.travel);
        if (lo < to) {
            if (k > 0) {
                const double t = std::max(lo, from + (w.load + w.travel * k - up_time) / k);
                if (t < to) return t;
            } else if (up_time >= w.load) {
                return lo;
            }
        }
        if (i == change.size()) return kInf;  // never: k = 0 and the work is not covered
        up_time += k * (to - from);
        for (; i < change.size() && change[i].first == to; ++i) k += change[i].second;
        from = to;
    }
}

// mtbf without repair, with or without scripted failures: robot r (first scripted failure s_r,
// +inf when none) has a_r(T) = mtbf (1 - e^{-min(T, s_r)/mtbf}) and u_r(T) = e^{-T/mtbf} while
// T < s_r, 0 after. Between consecutive s_r the condition reads, with x = e^{-T/mtbf}, k robots
// not yet scripted down and C = Σ a_r(s_r) of the others:  C + k mtbf - k (mtbf + L) x >= W.
double no_repair_bound(const Work& w, double mtbf, const std::vector<std::vector<double>>& down) {
    std::vector<double> first;
    for (const auto& robot : down)
        if (!robot.empty()) first.push_back(robot.front());
    std::sort(first.begin(), first.end());
    double from = 0, done = 0;  // C
    double k = w.robots;
    for (std::size_t i = 0;; ++i) {
        const double to = i < first.size() ? first[i] : kInf;
        const double lo = std::max(from, w.travel);
        if (lo < to) {
            if (k > 0) {
                // x <= X = 1 - (W - C + k L) / (k (mtbf + L)); T = -mtbf ln X, by log1p.
                const double gap = (w.load - done + k * w.travel) / (k * (mtbf + w.travel));
                if (gap <= 0) return lo;
                const double t = gap < 1 ? -mtbf * std::log1p(-gap) : kInf;
                if (std::max(lo, t) < to) return std::max(lo, t);
            } else if (done >= w.load) {
                return lo;
            }
        }
        if (i == first.size()) return kInf;
        done -= mtbf * std::expm1(-to / mtbf);
        k -= 1;
        from = to;
    }
}

// The condition of the repair case at T: n_r (E a(T) - L u(T)) - W.
double renewal_margin(const Work& w, double t, double mtbf, double repair) {
    const Availability v = robot_availability(t, mtbf, repair);
    return w.robots * (v.uptime - w.travel * v.up) - w.load;
}

// mtbf with repair (no scripted failures). u oscillates, so the condition need not be monotone:
// it is scanned on [L, T_up] and its first crossing bisected to kTolerance. T_up is where
// E a(T) >= W/n_r + L (E a is increasing and u <= 1, so the condition holds from T_up on). The
// scan step is min(mtbf, repair)/8, the time scale on which u changes, but at most
// kMaxScanPoints points: a crossing narrower than the step can be missed.
double renewal_bound(const Work& w, double mtbf, double repair) {
    const double target = w.load / w.robots + w.travel;
    if (target / mtbf > kMaxFailures) return kNaN;  // E a(T_up) / mtbf failures per robot
    const double lo = w.travel;
    if (renewal_margin(w, lo, mtbf, repair) >= 0) return lo;
    double below = lo, hi = std::max(lo, target);
    while (robot_availability(hi, mtbf, repair).uptime < target) below = hi, hi *= 2;
    while (hi - below > 1e-9 * hi) {  // T_up need not be sharp: it only ends the scan
        const double mid = 0.5 * (below + hi);
        if (mid <= below || mid >= hi) break;
        (robot_availability(mid, mtbf, repair).uptime < target ? below : hi) = mid;
    }
    // (Never below the doubles' spacing at hi, so the scan always advances.)
    const double step =
        std::max({std::min(mtbf, repair) / 8, (hi - lo) / kMaxScanPoints, hi * 1e-15});
    double prev = lo;
    for (double t = std::min(hi, lo + step);; t = std::min(hi, t + step)) {
        if (t >= hi || renewal_margin(w, t, mtbf, repair) >= 0) {
            double a = prev, b = t;  // margin(a) < 0 <= margin(b)
            // To kTolerance, or to the doubles' own spacing once that is coarser (T above
            // about 2^33 steps): a midpoint equal to an end ends it.
            while (b - a > kTolerance) {
                const double mid = 0.5 * (a + b);
                if (mid <= a || mid >= b) break;
                (renewal_margin(w, mid, mtbf, repair) >= 0 ? b : a) = mid;
            }
            return b;
        }
        prev = t;
    }
}

}  // namespace

// One robot: P(up at t) = Σ_{n >= 0, nR <= t} Pois(n; λ(t - nR)) and
// E a(t) = Σ_n (1/λ) P(Pois(λ(t - nR)) >= n + 1) = Σ_n (1/λ) P(n + 1, λ(t - nR)), λ = 1/mtbf.
// Term n is the robot being up at t after exactly n failures, repaired. The terms are summed
// outwards from n* = λt / (1 + λR), where the transition lies; P(n + 1, λ(t - nR)) falls with n,
// so once a term's Q is below 1e-17 every lower n counts 1 (and its pmf, below its Q, nothing),
// and once a term's P is below 1e-18 no higher n counts.
Availability robot_availability(double t, double mtbf, double repair) {
    if (!(t > 0)) return {1.0, 0.0};
    if (!(repair > 0) || t < repair) return {std::exp(-t / mtbf), -mtbf * std::expm1(-t / mtbf)};
    const double lam = 1.0 / mtbf;
    const double last = std::floor(t / repair);
    const double centre = std::min(last, std::floor(lam * t / (1.0 + lam * repair)));
    double up = 0, count = 0;  // Σ pmf, Σ P(n + 1, μ_n)
    for (double n = centre; n >= 0; n -= 1) {
        const double mu = lam * (t - n * repair);
        const GammaPQ g = gamma_pq(n + 1.0, mu);
        count += g.p;
        up += poisson_pmf(n, mu);
        if (g.q < 1e-17) {
            count += n;  // n = 0 .. n - 1 each count 1
            break;
        }
    }
    for (double n = centre + 1; n <= last; n += 1) {
        const double mu = lam * (t - n * repair);
        const GammaPQ g = gamma_pq(n + 1.0, mu);
        count += g.p;
        up += poisson_pmf(n, mu);
        if (g.p < 1e-18) break;
    }
    return {std::min(1.0, up), mtbf * count};
}

LowerBounds lower_bounds(const ScenarioInfo& info, const FailurePlan& plan) {
    LowerBounds b = lower_bounds(info);
    if (!plan.on()) return b;
    const Work w{b.expected_load, info.segments * static_cast<double>(info.move_steps),
                 static_cast<double>(info.robots)};
    const double mtbf = plan.mtbf_ticks / static_cast<double>(kTicksPerStep);
    const double repair = to_steps(plan.repair_ticks);
    const auto down = accepted_failures(plan, info.robots);
    if (!(mtbf > 0))
        b.failure = scripted_bound(w, down, repair);
    else if (repair == 0)
        b.failure = no_repair_bound(w, mtbf, down);
    else if (plan.scripted.empty())
        b.failure = renewal_bound(w, mtbf, repair);
    // else: mtbf, scripted failures and repair together: not derived, NaN (docs/model.md)
    return b;
}

// ---- The bound of one pipeline (docs/model.md, "A bound for every run") --------------------

namespace {

// `loads` into `sorted`, largest first: a counting sort when the loads are small (the usual
// case: a few hundred steps at most), else std::sort.
void sort_descending(std::span<const std::int32_t> loads, std::vector<long long>& sorted,
                     std::vector<std::uint32_t>& counts) {
    const std::int32_t top = *std::max_element(loads.begin(), loads.end());
    if (top < 0 || top > 4 * static_cast<std::int64_t>(loads.size()) + 1024) {
        sorted.assign(loads.begin(), loads.end());
        std::sort(sorted.begin(), sorted.end(), std::greater<>());
        return;
    }
    counts.assign(static_cast<std::size_t>(top) + 1, 0);
    for (const std::int32_t m : loads) ++counts[static_cast<std::size_t>(m)];
    sorted.clear();
    for (std::int32_t v = top; v >= 0; --v)
        sorted.insert(sorted.end(), counts[static_cast<std::size_t>(v)], v);
}

// A lower bound on the makespan of the loads on `robots` identical robots (P||Cmax): the mean
// (rounded up: a robot's work is a whole number of steps), and for every j, the j + 1 smallest
// of the jR + 1 largest loads (some robot gets j + 1 of them). `sorted` is scratch space.
double makespan_bound(std::span<const std::int32_t> loads, int robots,
                      std::vector<long long>& sorted, std::vector<std::uint32_t>& counts) {
    if (loads.empty()) return 0;
    sort_descending(loads, sorted, counts);
    // sorted[i] becomes the sum of the i + 1 largest loads.
    for (std::size_t i = 1; i < sorted.size(); ++i) sorted[i] += sorted[i - 1];
    double best = std::ceil(static_cast<double>(sorted.back()) / robots);
    const auto n = static_cast<long long>(sorted.size());
    for (long long j = 0; j * robots + 1 <= n; ++j) {
        const long long top = j * robots;     // 0-based index of the (jR + 1)-th largest
        const long long below = top - j - 1;  // the loads top - j .. top are summed
        const long long sum = sorted[static_cast<std::size_t>(top)] -
                              (below >= 0 ? sorted[static_cast<std::size_t>(below)] : 0);
        best = std::max(best, static_cast<double>(sum));
    }
    return best;
}

// Scratch space of instance_bound(), kept per thread: a run's bound allocates nothing.
struct InstanceScratch {
    std::vector<long long> sorted, prefix;
    std::vector<std::uint32_t> counts;
    std::vector<std::int32_t> suffix_max;
    std::vector<double> E, ranks;
};

// ranks[a] = Σ_{y=1}^{R-1} max(0, a - y k) for a = 0..n: the segments the robots behind (or
// ahead of) one on segment a are at least from it, summed. It grows by the number of y with
// y k <= a - 1, counted as a passes the multiples of k (no division per segment).
void rank_sums(int n, long long k, int robots, std::vector<double>& ranks) {
    ranks.assign(static_cast<std::size_t>(n) + 1, 0);
    long long count = 0, next = k;
    for (int a = 1; a <= n; ++a) {
        if (a - 1 == next && count < robots - 1) {
            ++count;
            next += k;
        }
        ranks[static_cast<std::size_t>(a)] =
            ranks[static_cast<std::size_t>(a) - 1] + static_cast<double>(count);
    }
}

}  // namespace

InstanceBound instance_bound(const ScenarioInfo& info, std::span<const std::int32_t> load) {
    const int n = info.segments;
    const double L = info.move_steps;
    const int R = info.robots;
    const long long k = info.reach;
    const long long D = (R - 1) * k;  // the chain's longest span
    if (load.size() != static_cast<std::size_t>(n) + 1)
        throw std::invalid_argument("instance_bound: one load per segment 0..n_s expected");
    thread_local InstanceScratch w;
    InstanceBound b;
    b.work =
        n * L + makespan_bound(load.subspan(1, static_cast<std::size_t>(n)), R, w.sorted, w.counts);
    // prefix[i] = Σ_{h<=i} m_h; suffix_max[i] = max_{h>=i} m_h.
    w.prefix.assign(static_cast<std::size_t>(n) + 1, 0);
    for (int i = 1; i <= n; ++i) w.prefix[i] = w.prefix[i - 1] + load[i];
    w.suffix_max.assign(static_cast<std::size_t>(n) + 2, 0);
    for (int i = n; i >= 1; --i) w.suffix_max[i] = std::max(w.suffix_max[i + 1], load[i]);
    rank_sums(n, k, R, w.ranks);
    // E(i): a bound on the completion of task i. best = max_{h <= i-D-1} E(h) - h L.
    w.E.assign(static_cast<std::size_t>(n) + 1, 0);
    double best = -std::numeric_limits<double>::infinity();
    for (int i = 1; i <= n; ++i) {
        const long long before = i - D - 1;  // tasks 1..before are done when task i starts
        if (before >= 1) best = std::max(best, w.E[before] - before * L);
        const double walked = i * L + L * w.ranks[static_cast<std::size_t>(i) - 1];
        const double start_work = (walked + (before >= 1 ? w.prefix[before] : 0)) / R;
        double start = std::max(i * L, start_work);
        if (before >= 1) start = std::max(start, (i - D) * L + best);
        w.E[i] = start + load[i];
        b.chain = std::max(b.chain, w.E[i] + (n - i) * L);
        // After task i: the robots stand at most x k past it (rank x from the rear), and the
        // tasks past i + D all start later.
        const long long past = i + D;
        double tail = L * ((n - i) + w.ranks[static_cast<std::size_t>(n - i)]);
        if (past < n) tail += static_cast<double>(w.prefix[n] - w.prefix[past]);
        double after = tail / R;
        if (past < n) after = std::max(after, (n - past) * L + w.suffix_max[past + 1]);
        b.split = std::max(b.split, w.E[i] + after);
    }
    b.value = std::max({b.work, b.chain, b.split});
    return b;
}

}  // namespace seqalloc
