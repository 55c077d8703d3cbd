#include "core/kernel/task_field.hpp"

#include <cmath>

#include "core/base/streams.hpp"

namespace seqalloc {

std::int32_t TaskField::draw_load(double mean, double alpha, Rng& rng) noexcept {
    const double x = rng.normal(mean, alpha * mean);
    const double r =
        std::floor(x + 0.5);  // round half up; std::round differs at .5 only in sign handling
    return r < 1.0 ? 1 : (r > 1e9 ? 1000000000 : static_cast<std::int32_t>(r));
}

std::int32_t TaskField::draw_prior(const ScenarioInfo& info, int segment, Rng& leak_rng,
                                   Rng& load_rng, bool& leaks) noexcept {
    leaks = leak_rng.uniform() < info.p_leak;
    return draw_load(leaks ? info.mu_leak : info.base_mean(segment), info.alpha, load_rng);
}

void TaskField::generate(const ScenarioInfo& info, std::uint64_t seed, std::uint64_t run) {
    Rng leak_rng = stream(seed, run, Purpose::leak);
    Rng load_rng = stream(seed, run, Purpose::task_load);
    generate(info, leak_rng, load_rng);
}

void TaskField::generate(const ScenarioInfo& info, Rng& leak_rng, Rng& load_rng) {
    const auto n = static_cast<std::size_t>(info.segments) + 1;
    load.assign(n, 0);
    leak.assign(n, 0);
    for (int s = 1; s <= info.segments; ++s) {
        bool leaks = false;
        load[static_cast<std::size_t>(s)] = draw_prior(info, s, leak_rng, load_rng, leaks);
        leak[static_cast<std::size_t>(s)] = leaks ? 1 : 0;
    }
}

long long TaskField::total() const noexcept {
    long long t = 0;
    for (auto v : load) t += v;
    return t;
}

}  // namespace seqalloc
