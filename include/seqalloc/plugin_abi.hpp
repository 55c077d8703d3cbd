// seqalloc/plugin_abi.hpp — the plugin ABI: the C descriptor a plugin exports, and the macros
// that build it from a Policy class.
//
// A plugin never includes this header itself: seqalloc/policy.hpp includes it at its end, and
// SEQALLOC_POLICY_PLUGIN(Class, "name", "version") is all a plugin writes. The host
// (core/runtime/plugin_loader.cpp) finds one extern "C" symbol, seqalloc_policy_entry_v1, and
// reads the struct it returns; struct_size lets fields be appended without a new API version
// (docs/plugins.md, "Appendix: the ABI and its history"). The layout of
// seqalloc_policy_plugin_v1 is frozen: append, never reorder or resize.
#pragma once
#include <cstddef>
#include <cstdint>
#include <exception>
#include <iterator>

#include "seqalloc/policy.hpp"

// ---- The plugin ABI: a plain C struct behind one versioned extern "C" symbol. ----
extern "C" {

#define SEQALLOC_POLICY_API_VERSION 1u
#define SEQALLOC_POLICY_ENTRY       "seqalloc_policy_entry_v1"

struct seqalloc_trainer_v1;  // optional training entry (seqalloc/trainer.hpp)

typedef struct seqalloc_policy_plugin_v1 {
    std::uint32_t api_version;  // SEQALLOC_POLICY_API_VERSION the plugin was built against
    std::uint32_t struct_size;  // sizeof(seqalloc_policy_plugin_v1), so fields can be appended
    const char* name;
    const char* version;
    // Returns nullptr and writes a one-line reason into err on failure; never throws.
    seqalloc::Policy* (*create)(const seqalloc::PolicyConfig* config, char* err,
                                std::size_t err_len);
    void (*destroy)(seqalloc::Policy* policy);
    const seqalloc_trainer_v1* trainer;  // nullptr when the policy does not learn
    // Appended: the declared options (the policy class's kOptions; none declared: it accepts
    // none). A plugin whose struct_size ends before these fields was built before options
    // were declared: the host passes its options unchecked and warns once.
    const seqalloc::Option* options;
    std::uint32_t option_count;
    // Appended: SEQALLOC_POLICY_FEATURES of the header the plugin was built with. Bit 0: its
    // Policy class has rank_batch in its vtable. The host wraps the policies of a plugin whose
    // struct_size ends before this field (built before rank_batch existed), so that calling
    // rank_batch on them is safe (it returns false). Bit 1: it has value() as well; the host
    // wraps the policies of a plugin without that bit so that value() returns false.
    std::uint64_t features;
} seqalloc_policy_plugin_v1;

#define SEQALLOC_POLICY_FEATURE_RANK_BATCH 1ull
#define SEQALLOC_POLICY_FEATURE_VALUE      2ull
#define SEQALLOC_POLICY_FEATURES \
    (SEQALLOC_POLICY_FEATURE_RANK_BATCH | SEQALLOC_POLICY_FEATURE_VALUE)

typedef const seqalloc_policy_plugin_v1* (*seqalloc_policy_entry_fn)(void);
}

namespace seqalloc::detail {
template <class P>
Policy* create_policy(const PolicyConfig* config, char* err, std::size_t err_len) noexcept {
    try {
        return new P(*config);
    } catch (const std::exception& e) {
        report_error(err, err_len, e.what());
    } catch (...) {
        report_error(err, err_len, "unknown exception");
    }
    return nullptr;
}
template <class P>
void destroy_policy(Policy* p) noexcept {
    delete static_cast<P*>(p);
}
// P::kOptions when the policy declares options, else an empty table.
template <class P>
constexpr const Option* options_of() noexcept {
    if constexpr (requires { P::kOptions; }) return P::kOptions;
    return nullptr;
}
template <class P>
constexpr std::uint32_t option_count_of() noexcept {
    if constexpr (requires { P::kOptions; })
        return static_cast<std::uint32_t>(std::size(P::kOptions));
    return 0;
}
}  // namespace seqalloc::detail

#define SEQALLOC_POLICY_PLUGIN_WITH_TRAINER(Class, Name, Version, TrainerPtr)          \
    extern "C" __attribute__((visibility("default"))) const seqalloc_policy_plugin_v1* \
    seqalloc_policy_entry_v1(void) {                                                   \
        static const seqalloc_policy_plugin_v1 plugin = {                              \
            SEQALLOC_POLICY_API_VERSION,                                               \
            sizeof(seqalloc_policy_plugin_v1),                                         \
            Name,                                                                      \
            Version,                                                                   \
            &seqalloc::detail::create_policy<Class>,                                   \
            &seqalloc::detail::destroy_policy<Class>,                                  \
            TrainerPtr,                                                                \
            seqalloc::detail::options_of<Class>(),                                     \
            seqalloc::detail::option_count_of<Class>(),                                \
            SEQALLOC_POLICY_FEATURES};                                                 \
        return &plugin;                                                                \
    }

#define SEQALLOC_POLICY_PLUGIN(Class, Name, Version) \
    SEQALLOC_POLICY_PLUGIN_WITH_TRAINER(Class, Name, Version, nullptr)
