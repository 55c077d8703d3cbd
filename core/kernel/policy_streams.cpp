#include "core/kernel/policy_streams.hpp"

#include <openssl/evp.h>

#include <array>
#include <cstring>
#include <stdexcept>

namespace seqalloc {

std::uint64_t policy_stream_key(std::uint64_t seed, std::uint64_t run, Purpose purpose) {
    static constexpr char kTag[] = "seqalloc policy stream v2";  // with its NUL
    std::array<unsigned char, sizeof(kTag) + 24> msg{};
    std::memcpy(msg.data(), kTag, sizeof(kTag));
    const std::uint64_t words[3] = {seed, run, static_cast<std::uint64_t>(purpose)};
    for (int w = 0; w < 3; ++w)
        for (int b = 0; b < 8; ++b)
            msg[sizeof(kTag) + static_cast<std::size_t>(8 * w + b)] =
                static_cast<unsigned char>(words[w] >> (8 * b));
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    if (EVP_Digest(msg.data(), msg.size(), md, &len, EVP_sha256(), nullptr) != 1 || len < 8)
        throw std::runtime_error("policy stream: OpenSSL's SHA-256 failed");
    std::uint64_t key = 0;
    for (int b = 0; b < 8; ++b) key |= static_cast<std::uint64_t>(md[b]) << (8 * b);
    return key;
}

}  // namespace seqalloc
