// The lower bounds must print the paper's own figures (§V-A) to one decimal.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <cmath>

#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "seqalloc/random.hpp"

using namespace seqalloc;

namespace {
std::string one_decimal(double v) {
    return fmt::format("{:.1f}", v);
}
ScenarioDef table2(int c, int robots) {
    ScenarioDef d = default_scenario();
    d.model.robots = robots;
    if (c == 2) d.model.high_every = 10;
    if (c == 3) d.model.mu_low = 5;
    if (c == 4) d.model.alpha = 0.02;
    return d;
}

// Case 1 with 5 robots: W = E(Σ m_i) = 2045.1, L = n_s n_l = 300.
constexpr double kW = 2045.1, kL = 300.0, kRobots = 5;

FailurePlan plan_of(double mtbf, double repair, const char* scripted = "none") {
    FailureConfig c;
    c.mtbf = mtbf;
    c.repair = repair;
    c.scripted = scripted;
    return make_plan(c, 5);
}
double failure_bound(double mtbf, double repair, const char* scripted = "none") {
    return lower_bounds(table2(1, 5).info(), plan_of(mtbf, repair, scripted)).failure;
}
// The condition of the repair case: n_r (E a(T) - L u(T)) - W >= 0.
double margin(double t, double mtbf, double repair) {
    const Availability v = robot_availability(t, mtbf, repair);
    return kRobots * (v.uptime - kL * v.up) - kW;
}
}  // namespace

TEST_CASE("bounds reproduce the paper's printed values") {
    struct Row {
        int c, robots;
        const char *greedy, *dqn;
    };
    const Row rows[] = {{1, 5, "889.0", "853.0"},
                        {3, 5, "978.3", "888.3"},
                        {1, 7, "729.3", "695.0"},
                        {1, 9, "637.2", "607.2"}};
    for (const auto& r : rows) {
        INFO("case " << r.c << ", " << r.robots << " robots");
        const LowerBounds b = lower_bounds(table2(r.c, r.robots).info());
        CHECK(one_decimal(b.greedy) == r.greedy);
        CHECK(one_decimal(b.dqn) == r.dqn);
    }
}

TEST_CASE("for_each_bound names every number of LowerBounds but failure, with its value") {
    LowerBounds b;
    b.ideal = 1.5;
    b.greedy = 2.5;
    b.dqn = 3.5;
    b.expected_load = 4.5;
    b.xi_greedy = 5.5;
    b.xi_dqn = 6.5;
    b.high_tasks = 7;
    b.low_tasks = 8;
    std::vector<std::pair<std::string, double>> seen;
    int ints = 0;
    for_each_bound(b, [&](const char* name, auto value) {
        seen.emplace_back(name, static_cast<double>(value));
        ints += std::is_same_v<decltype(value), int>;
    });
    const std::vector<std::pair<std::string, double>> expected = {
        {"ideal", 1.5},     {"greedy", 2.5}, {"dqn", 3.5},      {"expected_load", 4.5},
        {"xi_greedy", 5.5}, {"xi_dqn", 6.5}, {"high_tasks", 7}, {"low_tasks", 8}};
    CHECK(seen == expected);
    CHECK(ints == 2);  // the task counts stay integers (JSON and Python show them as such)
}

TEST_CASE("ideal bound is eq. (2) and bounds are ordered") {
    const LowerBounds b = lower_bounds(table2(1, 5).info());
    CHECK(b.high_tasks == 60);
    CHECK(b.low_tasks == 240);
    CHECK(b.expected_load == Approx(2045.1));
    CHECK(b.ideal == Approx(709.02));
    CHECK(b.xi_greedy == Approx(900.0));
    CHECK(b.xi_dqn == Approx(720.0));
    CHECK(b.ideal <= b.dqn);
    CHECK(b.dqn <= b.greedy);
}

TEST_CASE("xi is clipped at zero, so no bound falls below the ideal one") {
    ScenarioDef d = table2(1, 5);
    d.model.mu_high = 3;  // high loads too small to make anyone wait
    const LowerBounds b = lower_bounds(d.info());
    CHECK(b.xi_greedy == 0.0);
    CHECK(b.xi_dqn == 0.0);
    CHECK(b.greedy == Approx(b.ideal));
}

TEST_CASE("the greedy xi grows with n_r and the DQN xi does not (§III, §IV-A)") {
    double last = -1;
    for (int n = 2; n <= 12; ++n) {
        const LowerBounds b = lower_bounds(table2(1, n).info());
        CHECK(b.xi_greedy >= last);
        last = b.xi_greedy;
        CHECK(b.xi_dqn == Approx(720.0));
    }
}

// ---- The bound with failures (docs/model.md, "A bound with failures") ----

TEST_CASE("failure bound: without failures the bounds are exactly the plain ones, failure NaN") {
    for (int c : {1, 2, 3, 4}) {
        const ScenarioInfo info = table2(c, 7).info();
        const LowerBounds a = lower_bounds(info);
        const LowerBounds b = lower_bounds(info, FailurePlan{});
        CHECK(std::isnan(a.failure));
        CHECK(std::isnan(b.failure));
        CHECK(a.expected_load == b.expected_load);
        CHECK(a.ideal == b.ideal);
        CHECK(a.greedy == b.greedy);
        CHECK(a.dqn == b.dqn);
        CHECK(a.xi_greedy == b.xi_greedy);
        CHECK(a.xi_dqn == b.xi_dqn);
        CHECK(a.high_tasks == b.high_tasks);
        CHECK(a.low_tasks == b.low_tasks);
    }
    // with failures the other fields do not change either
    const LowerBounds f = lower_bounds(table2(1, 5).info(), plan_of(1000, 0));
    CHECK(f.ideal == lower_bounds(table2(1, 5).info()).ideal);
    CHECK(f.greedy == lower_bounds(table2(1, 5).info()).greedy);
}

TEST_CASE("failure bound: mtbf -> infinity converges to eq. (2)") {
    const double ideal = lower_bounds(table2(1, 5).info()).ideal;  // 709.02
    CHECK(failure_bound(1e9, 0) == Approx(ideal).margin(1e-3));
    CHECK(failure_bound(1e9, 50) == Approx(ideal).margin(1e-3));
    CHECK(failure_bound(1e9, 0) > ideal);  // every finite mtbf costs something
}

TEST_CASE("failure bound: mtbf without repair is the closed form, +inf when n_r mtbf <= W") {
    for (double m : {2000.0, 1000.0, 500.0, 420.0}) {
        INFO("mtbf " << m);
        // n_r m (1 - x) >= W + n_r L x, x = e^{-T/m}:  T = -m ln((n_r m - W) / (n_r (m + L)))
        const double t = -m * std::log((kRobots * m - kW) / (kRobots * (m + kL)));
        CHECK(failure_bound(m, 0) == Approx(t).epsilon(1e-12));
    }
    CHECK(failure_bound(2000, 0) == Approx(737.118).margin(1e-3));
    CHECK(std::isinf(failure_bound(kW / kRobots * 0.999, 0)));
    CHECK(std::isinf(failure_bound(kW / kRobots, 0)));
    CHECK(std::isfinite(failure_bound(kW / kRobots * 1.01, 0)));
    // with repair the expected robot-time grows without end: always finite
    CHECK(std::isfinite(failure_bound(kW / kRobots * 0.5, 50)));
}

TEST_CASE("failure bound: the bound grows as mtbf shrinks, and with the repair time") {
    double last = lower_bounds(table2(1, 5).info()).ideal;
    for (double m : {1e6, 4000.0, 2000.0, 1000.0, 500.0, 420.0}) {
        INFO("mtbf " << m);
        const double b = failure_bound(m, 0);
        CHECK(b > last);
        last = b;
    }
    last = lower_bounds(table2(1, 5).info()).ideal;
    for (double m : {1e6, 2000.0, 1000.0, 500.0, 250.0, 100.0, 20.0, 5.0, 1.0}) {
        INFO("mtbf " << m);
        const double b = failure_bound(m, 50);
        CHECK(b > last);
        CHECK(b < failure_bound(m, 100));
        last = b;
    }
    // repair only helps
    CHECK(failure_bound(1000, 50) < failure_bound(1000, 0));
}

TEST_CASE("failure bound: one robot's availability u(t) and E a(t), by hand") {
    const double m = 100, R = 50;
    // before the first repair can end: the robot is up iff it has not failed
    CHECK(robot_availability(30, m, R).up == Approx(std::exp(-0.3)).epsilon(1e-14));
    CHECK(robot_availability(30, m, R).uptime == Approx(m * (1 - std::exp(-0.3))).epsilon(1e-14));
    CHECK(robot_availability(30, m, 0).up == Approx(std::exp(-0.3)).epsilon(1e-14));
    // t = 120: n = 0, 1, 2 with λ(t - nR) = 1.2, 0.7, 0.2
    const Availability v = robot_availability(120, m, R);
    const double u = std::exp(-1.2) + 0.7 * std::exp(-0.7) + 0.2 * 0.2 / 2 * std::exp(-0.2);
    CHECK(v.up == Approx(u).epsilon(1e-13));
    // E a = m [P(Pois(1.2) >= 1) + P(Pois(0.7) >= 2) + P(Pois(0.2) >= 3)]
    const double a = m * ((1 - std::exp(-1.2)) + (1 - std::exp(-0.7) * (1 + 0.7)) +
                          (1 - std::exp(-0.2) * (1 + 0.2 + 0.02)));
    CHECK(v.uptime == Approx(a).epsilon(1e-13));
    // long run: the stationary availability m / (m + R)
    CHECK(robot_availability(1e5, m, R).up == Approx(m / (m + R)).epsilon(1e-9));
    CHECK(robot_availability(1e5, m, R).uptime / 1e5 == Approx(m / (m + R)).epsilon(1e-3));
    // many cycles (n* ~ 1000): the incomplete gamma stays stable
    const Availability far = robot_availability(1.5e5, 100, 50);
    CHECK(far.up == Approx(2.0 / 3).epsilon(1e-9));
    CHECK(far.uptime <= 1.5e5 * 2 / 3 + 100);
    CHECK(far.uptime >= 1.5e5 * 2 / 3 - 100);
}

TEST_CASE("failure bound: repair R -> large is the closed form without repair") {
    // T < R: no repair can have ended, the bound is the no-repair one
    CHECK(failure_bound(2000, 1e5) == Approx(failure_bound(2000, 0)).margin(2e-6));  // bisection
    CHECK(failure_bound(1000, 5e4) == Approx(failure_bound(1000, 0)).margin(2e-6));
    // and u, E a just after t = R add only the n = 1 term
    const Availability v = robot_availability(1000.5, 200, 1000);
    CHECK(v.up == Approx(std::exp(-1000.5 / 200) + 0.5 / 200 * std::exp(-0.5 / 200)));
    const double mu = 0.5 / 200;  // + 200 P(Pois(mu) >= 2)
    CHECK(v.uptime ==
          Approx(-200 * std::expm1(-1000.5 / 200) + 200 * (1 - std::exp(-mu) * (1 + mu)))
              .epsilon(1e-12));
}

TEST_CASE("failure bound: u(t) and E a(t) match a Monte Carlo of the alternating renewal") {
    // Exponential up-times (mean m), down-times R; N robots simulated; tolerance 4 standard
    // errors of the mean (sample variance), i.e. a false alarm about once in 10^4 per check.
    const double m = 60, R = 25;
    const std::vector<double> times = {20, 40, 75, 110, 140, 260};
    const int n = 40000;
    Rng rng(20261221);
    std::vector<double> up(times.size()), up2(times.size()), a(times.size()), a2(times.size());
    for (int i = 0; i < n; ++i) {
        std::vector<double> uptime(times.size(), 0);
        std::vector<int> is_up(times.size(), 0);
        double t = 0;
        while (t < times.back()) {
            const double fail = t + rng.exponential(m);
            for (std::size_t j = 0; j < times.size(); ++j) {
                uptime[j] += std::max(0.0, std::min(fail, times[j]) - std::min(t, times[j]));
                if (times[j] >= t && times[j] < fail) is_up[j] = 1;
            }
            t = fail + R;
        }
        for (std::size_t j = 0; j < times.size(); ++j) {
            up[j] += is_up[j];
            up2[j] += is_up[j];
            a[j] += uptime[j];
            a2[j] += uptime[j] * uptime[j];
        }
    }
    for (std::size_t j = 0; j < times.size(); ++j) {
        INFO("t = " << times[j]);
        const Availability v = robot_availability(times[j], m, R);
        const double mu = up[j] / n, ma = a[j] / n;
        const double se_u = std::sqrt((up2[j] / n - mu * mu) / n);
        const double se_a = std::sqrt((a2[j] / n - ma * ma) / n);
        CHECK(std::fabs(v.up - mu) < 4 * se_u);
        CHECK(std::fabs(v.uptime - ma) < 4 * se_a + 1e-9);
        CHECK(se_u < 0.003);  // the check is sharp enough to catch a wrong term
    }
}

TEST_CASE("failure bound: with repair it is the first T >= L where the condition holds") {
    struct Case {
        double m, R;
    };
    for (const Case c : {Case{500, 50}, Case{400, 200}, Case{150, 300}, Case{20, 5}, Case{5, 50}}) {
        INFO("mtbf " << c.m << ", repair " << c.R);
        const double b = failure_bound(c.m, c.R);
        REQUIRE(std::isfinite(b));
        CHECK(b >= kL);
        CHECK(margin(b, c.m, c.R) >= -1e-6);
        const double step = (b - kL) / 5000;
        double early = -1;  // the first grid point below b where the condition holds
        for (double t = kL; t < b - 1e-5 && early < 0; t += step)
            if (margin(t, c.m, c.R) >= 0) early = t;
        CHECK(early == -1);
    }
}

TEST_CASE("failure bound: a non-monotone condition gives its first crossing") {
    // n_l = 20 (L = 6000), short lifetimes, long repairs: P(up) swings with the repair cycle and
    // the condition holds, fails and holds again several times.
    struct Case {
        int move_steps;
        double mu_low, m, R;
    };
    for (const Case c : {Case{20, 2, 50, 800}, Case{20, 2, 100, 1600}, Case{5, 2, 50, 800},
                         Case{20, 0.2, 50, 800}, Case{1, 0.2, 50, 200}}) {
        INFO("n_l " << c.move_steps << ", mu_low " << c.mu_low << ", mtbf " << c.m << ", repair "
                    << c.R);
        ScenarioInfo info = table2(1, 5).info();
        info.move_steps = c.move_steps;
        info.mu_low = c.mu_low;
        info.mu_high = 12.5 * c.mu_low;
        info.mu_leak = 25 * c.mu_low;
        const LowerBounds lb = lower_bounds(info, plan_of(c.m, c.R));
        const double W = lb.expected_load, L = 300.0 * c.move_steps, b = lb.failure;
        auto holds = [&](double t) {
            const Availability v = robot_availability(t, c.m, c.R);
            return kRobots * (v.uptime - L * v.up) - W >= 0;
        };
        REQUIRE(std::isfinite(b));
        CHECK(b >= L);
        CHECK(holds(b + 1e-5));
        double early = -1;  // the first grid point below b where the condition holds
        for (double t = L; t < b - 1e-5 && early < 0; t += 0.25)
            if (holds(t)) early = t;
        CHECK(early == -1);
        bool fails_later = false;  // the case is really non-monotone
        for (double t = b; t < b + 20 * (c.m + c.R) && !fails_later; t += 0.5)
            fails_later = !holds(t);
        CHECK(fails_later);
    }
}

TEST_CASE("failure bound: scripted failures, by hand") {
    // Robot 0 down from 100 (the second 100:0 does nothing), robot 1 from 200, never repaired.
    // For T >= 300: 100 + 200 + 3T >= W + 3L  ->  T = (2045.1 + 900 - 300) / 3 = 881.7.
    CHECK(failure_bound(0, 0, "100:0, 100:0, 200:1") == Approx(881.7));
    CHECK(failure_bound(0, 0, "100:0, 200:1") == Approx(881.7));
    // A failure just before the bound makes it smaller: robot 4 at 700 need not walk to n_s;
    // 700 + 4T >= W + 4L holds from T = 636.3, so at 700 itself.
    CHECK(failure_bound(0, 0, "700:4") == Approx(700));
    // Repair 50: robot 0 down [100, 150), its failure at 120 does nothing (down), 160 counts:
    // down [160, 210); robot 1 down [200, 250). 150 robot-steps lost: 5T - 150 >= W + 5L.
    CHECK(failure_bound(0, 50, "100:0, 120:0, 160:0, 200:1") == Approx((kW + 5 * kL + 150) / 5));
    // A failure at the very tick of the repair finds the robot still down: does nothing.
    CHECK(failure_bound(0, 50, "100:0, 150:0") == Approx((kW + 5 * kL + 50) / 5));
    CHECK(failure_bound(0, 50, "100:0, 150.001:0") == Approx((kW + 5 * kL + 100) / 5));
    // Every robot down at 0, never repaired: +inf; repaired at 1000: 5 (T - 1000) >= W + 5L.
    CHECK(std::isinf(failure_bound(0, 0, "0:0, 0:1, 0:2, 0:3, 0:4")));
    CHECK(failure_bound(0, 1000, "0:0, 0:1, 0:2, 0:3, 0:4") == Approx((kW + 5 * kL) / 5 + 1000));
    // A failure after the bound changes nothing.
    CHECK(failure_bound(0, 0, "5000:2") == Approx(lower_bounds(table2(1, 5).info()).ideal));
}

TEST_CASE("failure bound: mtbf and scripted failures without repair; with repair NaN") {
    // robot 0 down at 0: four robots with mtbf 2000, the closed form with n_r = 4
    const double t = -2000 * std::log((4 * 2000 - kW) / (4 * (2000 + kL)));
    CHECK(failure_bound(2000, 0, "0:0") == Approx(t).epsilon(1e-12));
    CHECK(failure_bound(2000, 0, "5000:0") == Approx(failure_bound(2000, 0)).epsilon(1e-12));
    CHECK(failure_bound(2000, 0, "300:0") < failure_bound(2000, 0, "0:0"));
    CHECK(std::isnan(failure_bound(2000, 50, "300:0")));
    // the repair case refuses to follow more than 2000 expected failures per robot
    CHECK(std::isnan(failure_bound(0.3, 50)));
    CHECK(std::isfinite(failure_bound(0.4, 50)));
}
