// A plugin built before plugins declared their options: its descriptor ends at `trainer`.
// It must still load; its options are passed on unchecked (with a warning).
#include <seqalloc/policy.hpp>
namespace {
class Onward final : public seqalloc::Policy {
public:
    explicit Onward(const seqalloc::PolicyConfig&) {}
    void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override {
        for (int s : obs.free_tasks_within_reach()) out.push_back({s - obs.position(), true});
        out.push_back({obs.last_in_reach() - obs.position(), false});
    }
};
seqalloc::Policy* create(const seqalloc::PolicyConfig* c, char*, std::size_t) {
    return new Onward(*c);
}
void destroy(seqalloc::Policy* p) {
    delete p;
}
// The first seven fields of seqalloc_policy_plugin_v1, as plugins had them.
struct OldDescriptor {
    std::uint32_t api_version, struct_size;
    const char *name, *version;
    seqalloc::Policy* (*create)(const seqalloc::PolicyConfig*, char*, std::size_t);
    void (*destroy)(seqalloc::Policy*);
    const void* trainer;
};
}  // namespace
extern "C" __attribute__((visibility("default"))) const void* seqalloc_policy_entry_v1(void) {
    static const OldDescriptor d = {SEQALLOC_POLICY_API_VERSION,
                                    sizeof(OldDescriptor),
                                    "old",
                                    "0.9",
                                    &create,
                                    &destroy,
                                    nullptr};
    return &d;
}
