#include "core/kernel/policy_streams.hpp"

#include <openssl/evp.h>

#include <array>
#include <cstring>
#include <stdexcept>

namespace seqalloc {
namespace {

using Digest = std::array<std::uint64_t, 4>;

// SHA-256("seqalloc policy stream v2" NUL, le64(seed), le64(run)) as four little-endian words.
Digest digest(std::uint64_t seed, std::uint64_t run) {
    static constexpr char kTag[] = "seqalloc policy stream v2";  // with its NUL
    // Fetched once: an implicit fetch per call costs more than the hash of 42 bytes.
    static EVP_MD* const sha256 = EVP_MD_fetch(nullptr, "SHA256", nullptr);
    std::array<unsigned char, sizeof(kTag) + 16> msg{};
    std::memcpy(msg.data(), kTag, sizeof(kTag));
    for (int b = 0; b < 8; ++b) {
        msg[sizeof(kTag) + static_cast<std::size_t>(b)] =
            static_cast<unsigned char>(seed >> (8 * b));
        msg[sizeof(kTag) + 8 + static_cast<std::size_t>(b)] =
            static_cast<unsigned char>(run >> (8 * b));
    }
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    if (!sha256 || EVP_Digest(msg.data(), msg.size(), md, &len, sha256, nullptr) != 1 || len != 32)
        throw std::runtime_error("policy stream: OpenSSL's SHA-256 failed");
    Digest out{};
    for (std::size_t w = 0; w < 4; ++w)
        for (std::size_t b = 0; b < 8; ++b)
            out[w] |= static_cast<std::uint64_t>(md[8 * w + b]) << (8 * b);
    return out;
}

}  // namespace

std::uint64_t policy_stream_key(std::uint64_t seed, std::uint64_t run, Purpose purpose) {
    std::size_t word = 0;
    switch (purpose) {
        case Purpose::policy:
            word = 0;
            break;
        case Purpose::rollout:
            word = 1;
            break;
        case Purpose::partition:
            word = 2;
            break;
        case Purpose::training:
            word = 3;
            break;
        default:
            throw std::logic_error("policy_stream: a world purpose (use stream())");
    }
    // A run asks for its three streams in a row: the digest of the last (seed, run) is kept.
    thread_local std::uint64_t last_seed = 0, last_run = 0;
    thread_local Digest last = digest(0, 0);
    if (seed != last_seed || run != last_run) {
        last = digest(seed, run);
        last_seed = seed;
        last_run = run;
    }
    return last[word];
}

}  // namespace seqalloc
