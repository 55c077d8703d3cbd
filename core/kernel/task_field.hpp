// core/kernel/task_field.hpp — the realised task loads of one run (hidden from policies).
//
// The field of run r depends only on (scenario, seed, r): leaks come from the
// Purpose::leak stream and loads from Purpose::task_load, one draw each per segment
// in segment order, whatever the policy. So two policies run with the same seed are
// compared on the same pipelines (common random numbers).
#pragma once
#include <cstdint>
#include <vector>

#include "seqalloc/random.hpp"
#include "seqalloc/types.hpp"

namespace seqalloc {

struct TaskField {
    std::vector<std::int32_t> load;  // time steps per segment, index 0 unused
    std::vector<std::uint8_t> leak;  // 1 where the segment leaks

    // A load is N(μ, αμ) rounded to whole steps, at least 1 (§II, §V-A).
    static std::int32_t draw_load(double mean, double alpha, Rng& rng) noexcept;
    // One segment's load from its prior: leak or not from `leak_rng`, then the load from
    // `load_rng` (lookahead sandboxes pass one stream for both).
    static std::int32_t draw_prior(const ScenarioInfo& info, int segment, Rng& leak_rng,
                                   Rng& load_rng, bool& leaks) noexcept;

    void generate(const ScenarioInfo& info, std::uint64_t seed, std::uint64_t run);
    void generate(const ScenarioInfo& info, Rng& leak_rng, Rng& load_rng);
    long long total() const noexcept;
};

}  // namespace seqalloc
