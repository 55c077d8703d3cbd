// core/base/streams.hpp — the kernel's random streams, one per (seed, run, purpose).
//
// Every run draws from independent streams keyed by (campaign seed, run number, purpose),
// so changing how one purpose consumes numbers never shifts another, and run r gives the
// same numbers whatever thread or order it runs in. Kernel-internal: stream() is the world's
// derivation, and it is invertible (SplitMix), so it never seeds a stream a policy or trainer
// receives: those (policy, training, rollout, partition) come from the one-way policy_stream
// (core/kernel/policy_streams.hpp), and the task field stays hidden (§II: a load is known only
// once its task is done).
//
//   seqalloc::Rng loads = seqalloc::stream(seed, run, seqalloc::Purpose::task_load);
#pragma once
#include <cstdint>
#include <seqalloc/random.hpp>

namespace seqalloc {

// The stream layout: stored with every run (run_param `streams`); a campaign whose stored runs
// have another refuses to resume. 1: every stream from stream() (up to db2f6ee); 2: the
// streams a policy or trainer receives from policy_stream (SHA-256), the world's unchanged.
inline constexpr int kStreamLayout = 2;

// Values are part of the reproducibility contract: never renumber.
enum class Purpose : std::uint64_t {
    task_load = 1,      // Gaussian task loads of the task field
    leak = 2,           // which segments leak
    policy = 3,         // exploration / tie-breaking inside a policy (RunContext::rng; one-way)
    message_delay = 4,  // per-hop message delays
    link_loss = 5,      // lost transmissions
    training = 6,       // minibatches, weight initialisation (TrainerHost::training_rng; one-way)
    rollout = 7,        // lookahead sampling of unknown loads (RunContext::sampling_rng; one-way)
    medium_access = 8,  // slotted ALOHA transmit decisions
    partition = 9,      // improvement / maintain group draws (RoundControl::partition; one-way)
    failure = 10,       // robot lifetimes (mtbf): one sub-stream per robot, never the policy's
};

constexpr std::uint64_t mix64(std::uint64_t x) noexcept {
    std::uint64_t s = x;
    return splitmix64(s);
}

// The stream for one (seed, run, purpose); the derivation is pinned by tests.
constexpr Rng stream(std::uint64_t seed, std::uint64_t run, Purpose purpose) noexcept {
    std::uint64_t k = mix64(seed);
    k = mix64(k ^ (run * 0xd1342543de82ef95ULL + 1));
    k = mix64(k ^ (static_cast<std::uint64_t>(purpose) * 0xa0761d6478bd642fULL));
    return Rng(k);
}

}  // namespace seqalloc
