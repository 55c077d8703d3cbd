// core/kernel/policy_streams.hpp — the streams the kernel hands to policies and trainers.
//
// A world stream (core/base/streams.hpp: task loads, leaks, delays, losses, failures) comes from
// (seed, run, purpose) through SplitMix mixing, which is invertible: whoever holds one of those
// engines' outputs can walk back to the run's key and regenerate every other world stream. So
// no stream a policy or a trainer receives (RunContext::rng and sampling_rng, the partition
// draws it sees through Observation::group/maintain, TrainerHost::training_rng, the Python
// begin_run seed, which is ctx.rng's first output) is made that way: each is seeded by its own
// 8 bytes of SHA-256 over a domain tag and (seed, run), a one-way function. What a
// policy is handed then determines nothing about the world's streams, short of guessing the
// seed itself (docs/plugins.md, "What a policy cannot see").
//
//   ctx.rng = policy_stream(seed, run, Purpose::policy);
#pragma once
#include <cstdint>

#include "core/base/streams.hpp"

namespace seqalloc {

// The engine's 64-bit seed: SHA-256("seqalloc policy stream v2" NUL, le64(seed), le64(run)) read
// as four little-endian words, word 0 for Purpose::policy, 1 rollout, 2 partition, 3 training
// (the trainer's stream is run 0 of the training seed); one hash serves a run's streams. Throws
// std::logic_error for a world purpose. Pinned by tests/test_random.cpp.
std::uint64_t policy_stream_key(std::uint64_t seed, std::uint64_t run, Purpose purpose);

inline Rng policy_stream(std::uint64_t seed, std::uint64_t run, Purpose purpose) {
    return Rng(policy_stream_key(seed, run, purpose));
}

}  // namespace seqalloc
