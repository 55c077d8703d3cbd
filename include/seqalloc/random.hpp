// seqalloc/random.hpp — the random number engine and distributions policies draw from.
//
// A policy gets its streams ready-made in RunContext (rng, sampling_rng): the kernel
// derives them from (seed, run, purpose), and neither the seed nor the derivation is part
// of this API, so no plugin can regenerate the world's streams (the task loads, §II).
// The distributions are our own: std:: distributions are not specified bit-for-bit and
// differ between standard libraries.
//
//   void begin_run(const seqalloc::RunContext& ctx) override { rng_ = ctx.rng; }
//   double u = rng_.uniform();          // [0, 1)
//   double z = rng_.normal();           // N(0, 1), Marsaglia polar method
#pragma once
#include <cmath>
#include <cstdint>

namespace seqalloc {

__extension__ typedef unsigned __int128 u128_t;  // GCC/Clang: 64x64->128 multiply

// SplitMix64 (Steele, Lea, Flood 2014): a bijective mixer, used to derive seeds.
constexpr std::uint64_t splitmix64(std::uint64_t& state) noexcept {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// xoshiro256** 1.0 (Blackman & Vigna): fast, 256-bit state, passes BigCrush.
class Rng {
public:
    constexpr explicit Rng(std::uint64_t seed = 0) noexcept { reseed(seed); }

    // Raw state, for known-value tests against the reference implementation.
    static constexpr Rng from_state(std::uint64_t a, std::uint64_t b, std::uint64_t c,
                                    std::uint64_t d) noexcept {
        Rng r;
        r.s_[0] = a;
        r.s_[1] = b;
        r.s_[2] = c;
        r.s_[3] = d;
        return r;
    }

    constexpr void reseed(std::uint64_t seed) noexcept {
        std::uint64_t sm = seed;
        for (auto& w : s_) w = splitmix64(sm);
        has_spare_ = false;
    }

    constexpr std::uint64_t next_u64() noexcept {
        const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }

    // Uniform on [0, 1) with 53 random bits.
    constexpr double uniform() noexcept {
        return static_cast<double>(next_u64() >> 11) * 0x1.0p-53;
    }

    // Uniform integer in [0, n) by Lemire's multiply-shift with rejection (unbiased).
    std::uint64_t below(std::uint64_t n) noexcept {
        if (n == 0) return 0;
        u128_t m = static_cast<u128_t>(next_u64()) * n;
        auto low = static_cast<std::uint64_t>(m);
        if (low < n) {
            const std::uint64_t threshold = (0 - n) % n;
            while (low < threshold) {
                m = static_cast<u128_t>(next_u64()) * n;
                low = static_cast<std::uint64_t>(m);
            }
        }
        return static_cast<std::uint64_t>(m >> 64);
    }

    bool bernoulli(double p) noexcept { return uniform() < p; }

    // Standard normal by the Marsaglia polar method. Uses only +, *, sqrt (IEEE exact)
    // and log; the spare deviate is kept, so calls come in deterministic pairs.
    double normal() noexcept {
        if (has_spare_) {
            has_spare_ = false;
            return spare_;
        }
        double u, v, s;
        do {
            u = 2.0 * uniform() - 1.0;
            v = 2.0 * uniform() - 1.0;
            s = u * u + v * v;
        } while (s >= 1.0 || s == 0.0);
        const double f = std::sqrt(-2.0 * std::log(s) / s);
        spare_ = v * f;
        has_spare_ = true;
        return u * f;
    }

    double normal(double mean, double sd) noexcept { return mean + sd * normal(); }

    // Exponential with the given mean (inverse CDF).
    double exponential(double mean) noexcept { return -mean * std::log1p(-uniform()); }

private:
    static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
        return (x << k) | (x >> (64 - k));
    }
    std::uint64_t s_[4]{};
    double spare_ = 0.0;
    bool has_spare_ = false;
};

}  // namespace seqalloc
