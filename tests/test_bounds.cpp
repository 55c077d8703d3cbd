// The lower bounds must print the paper's own figures (§V-A) to one decimal.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <cmath>

#include "core/config/scenario.hpp"
#include "core/kernel/lower_bounds.hpp"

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
