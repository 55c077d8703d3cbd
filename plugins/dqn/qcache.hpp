// plugins/dqn/qcache.hpp — the network's outputs remembered by the bytes of its input.
//
// The Fig. 7 state takes few distinct values (relative positions, prior loads, status), and a
// rollout's sandboxes meet the same states again and again: its candidates and sampled worlds
// share their past, and the next decision's futures overlap this one's. A state seen before is
// not evaluated again. Exact: the key is the input's bytes, so a hit returns the very floats
// the network computed for them. Open addressing, a fixed table; when half full it is emptied
// (a later miss is evaluated again: only the speed depends on what is remembered).
//
//   QCache cache(inputs, outputs);
//   const std::uint64_t h = QCache::hash(x, inputs);
//   if (const float* q = cache.find(x, h)) ...        // else evaluate, then
//   std::copy(q, q + outputs, cache.insert(x, h));    // after room_for(1)
#pragma once
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

namespace seqalloc::dqn {

class QCache {
public:
    QCache() = default;
    QCache(int inputs, int outputs, int slots_log2 = 16)
        : in_(static_cast<std::size_t>(inputs)),
          out_(static_cast<std::size_t>(outputs)),
          mask_((std::size_t{1} << slots_log2) - 1),
          tags_(mask_ + 1, 0),
          keys_((mask_ + 1) * in_),
          values_((mask_ + 1) * out_),
          orders_((mask_ + 1) * out_) {}

    static std::uint64_t hash(const float* x, int n) noexcept {
        std::uint64_t h = 0x9e3779b97f4a7c15ULL;
        for (int i = 0; i < n; ++i) {
            std::uint32_t w;
            std::memcpy(&w, x + i, sizeof w);
            h = (h ^ w) * 0xbf58476d1ce4e5b9ULL;
            h ^= h >> 31;
        }
        return h | 1;  // 0 marks an empty slot
    }

    const float* find(const float* x, std::uint64_t h) const noexcept {
        for (std::size_t s = h & mask_;; s = (s + 1) & mask_) {
            if (tags_[s] == 0) return nullptr;
            if (tags_[s] == h && std::memcmp(&keys_[s * in_], x, in_ * sizeof(float)) == 0)
                return &values_[s * out_];
        }
    }
    // Empties the table unless `n` more entries fit (so pointers from find() and insert()
    // stay valid across the next n inserts).
    void room_for(std::size_t n) {
        if (used_ + n <= (mask_ + 1) / 2) return;
        std::fill(tags_.begin(), tags_.end(), 0);
        used_ = 0;
    }
    // Stores input x (absent: find() returned nullptr) and returns where its outputs go.
    float* insert(const float* x, std::uint64_t h) {
        std::size_t s = h & mask_;
        while (tags_[s] != 0) s = (s + 1) & mask_;
        tags_[s] = h;
        std::memcpy(&keys_[s * in_], x, in_ * sizeof(float));
        ++used_;
        return &values_[s * out_];
    }

    // Room for the outputs' ranking next to outputs `q` (a pointer from find or insert): the
    // inserter fills it, so that a hit needs no sort.
    std::uint8_t* order(const float* q) noexcept {
        return &orders_[static_cast<std::size_t>(q - values_.data())];
    }

private:
    std::size_t in_ = 0, out_ = 0, mask_ = 0, used_ = 0;
    std::vector<std::uint64_t> tags_;
    std::vector<float> keys_, values_;
    std::vector<std::uint8_t> orders_;
};

}  // namespace seqalloc::dqn
