// plugins/dqn/model.hpp — the DQN model file (docs/dqn.md).
//
// Layout (little-endian, as written on x86-64):
//   8 bytes   magic "SQDQNMDL"
//   u32       format version (kModelFormat)
//   u32       header length H, then H bytes of "key=value\n" text: layer shapes, state and
//             action definitions, k, load scale, gamma, training scenario, seed, tuples, ...
//   u64       parameter count N, then N float32 (the Mlp theta layout)
//   u64       checksum: FNV-1a 64 of every byte before it
// Loading refuses (std::runtime_error, one line) a bad magic, another version, a
// truncated or over-long file, a checksum mismatch, or shapes that do not fit the header.
#pragma once
#include <map>
#include <string>

#include "nn/mlp.hpp"

namespace seqalloc::dqn {

inline constexpr std::uint32_t kModelFormat = 1;
inline constexpr const char* kStateDef = "fig7-v1";
inline constexpr const char* kActionDef = "index=2*eta1+eta2";
// A state-value network (preset=value): one output, V(s) of the policy that made its tuples.
inline constexpr const char* kValueDef = "value";

struct Model {
    std::map<std::string, std::string>
        header;  // always has layers, leak, state, actions, k, load_scale
    Mlp net;

    int k() const { return std::stoi(header.at("k")); }
    bool is_value() const { return header.at("actions") == kValueDef; }
    double load_scale() const { return std::stod(header.at("load_scale")); }
    // The factor on the rewards the network was trained with (0.1 when the header predates it).
    double reward_scale() const {
        const auto it = header.find("reward_scale");
        return it == header.end() ? 0.1 : std::stod(it->second);
    }
    std::string header_text() const;
};

std::string serialize(const Model& m);
Model deserialize(const std::string& bytes, const std::string& what);
void save_model(const Model& m, const std::string& path);
Model load_model(const std::string& path);

std::uint64_t fnv1a64(const void* data, std::size_t n,
                      std::uint64_t h = 0xcbf29ce484222325ULL) noexcept;
std::string layers_text(const std::vector<int>& sizes);

}  // namespace seqalloc::dqn
