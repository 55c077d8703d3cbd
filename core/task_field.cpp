#include "core/task_field.hpp"

#include <cmath>

namespace seqalloc {

std::int32_t TaskField::draw_load(double mean, double alpha, Rng& rng) noexcept {
    const double x = rng.normal(mean, alpha * mean);
    const double r = std::floor(x + 0.5);  // round half up; std::round differs at .5 only in sign handling
    return r < 1.0 ? 1 : (r > 1e9 ? 1000000000 : static_cast<std::int32_t>(r));
}

void TaskField::generate(const ScenarioInfo& info, std::uint64_t seed, std::uint64_t run) {
    Rng leak_rng = Rng::stream(seed, run, Purpose::leak);
    Rng load_rng = Rng::stream(seed, run, Purpose::task_load);
    generate(info, leak_rng, load_rng);
}

void TaskField::generate(const ScenarioInfo& info, Rng& leak_rng, Rng& load_rng) {
    const auto n = static_cast<std::size_t>(info.segments) + 1;
    load.assign(n, 0);
    leak.assign(n, 0);
    for (int s = 1; s <= info.segments; ++s) {
        const bool leaks = leak_rng.uniform() < info.p_leak;
        leak[static_cast<std::size_t>(s)] = leaks ? 1 : 0;
        const double mean = leaks ? info.mu_leak : info.base_mean(s);
        load[static_cast<std::size_t>(s)] = draw_load(mean, info.alpha, load_rng);
    }
}

long long TaskField::total() const noexcept {
    long long t = 0;
    for (auto v : load) t += v;
    return t;
}

}  // namespace seqalloc
