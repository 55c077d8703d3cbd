// A plugin that claims another API version: loading it must fail cleanly.
#include <seqalloc/policy.hpp>
extern "C" __attribute__((visibility("default"))) const seqalloc_policy_plugin_v1*
seqalloc_policy_entry_v1(void) {
    static const seqalloc_policy_plugin_v1 p = {999u,     sizeof(seqalloc_policy_plugin_v1),
                                                "future", "9.9.9",
                                                nullptr,  nullptr,
                                                nullptr,  nullptr,
                                                0};
    return &p;
}
