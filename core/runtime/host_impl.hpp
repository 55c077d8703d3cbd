// core/runtime/host_impl.hpp — the kernel's implementation of seqalloc::Host (seqalloc/host.hpp).
//
// One KernelHost per worker thread: sandboxes are Simulation copies, and policies a
// plugin asks for come from a process-wide cache of loaded libraries.
#pragma once
#include <seqalloc/host.hpp>

#include "core/kernel/simulation.hpp"

namespace seqalloc {

class KernelHost final : public Host {
public:
    explicit KernelHost(int threads = 1) noexcept : threads_(threads < 1 ? 1 : threads) {}
    int threads() const override { return threads_; }
    std::unique_ptr<Sandbox> make_sandbox(const Observation& obs, Rng& rng) const override;
    PolicyPtr create_policy(const std::string& spec, const PolicyConfig& config) const override;
    void advance_all(std::span<Sandbox* const> boxes, Policy& base, double steps,
                     std::span<double> rewards) const override;

private:
    int threads_;
};

// Draws the loads a robot that knows `obs` would expect: done tasks keep their known
// load; the others are drawn from the priors (leak with p_lek); a task under way lasts
// longer than the time already spent on it (rejection from the same prior).
void sample_field(const Observation& obs, Rng& rng, TaskField& out);

}  // namespace seqalloc
