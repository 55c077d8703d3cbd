// An example policy built out of the seqalloc tree (docs/plugins.md walks through it).
// "Lazy": do the task on my own segment if it is free, else the farthest free task in
// reach, else move as far as allowed.
#include <algorithm>
#include <seqalloc/policy.hpp>

class Lazy final : public seqalloc::Policy {
public:
    explicit Lazy(const seqalloc::PolicyConfig& config) : prefer_far_(config.get("prefer") != "near") {}

    void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override {
        const int p = obs.position();
        const int last = std::min(p + obs.reach(), obs.segments());
        if (obs.status(p) == seqalloc::TaskStatus::free) out.push_back({0, true});
        for (int i = 0; i <= last - p; ++i) {
            const int s = prefer_far_ ? last - i : p + i;
            if (obs.status(s) == seqalloc::TaskStatus::free) out.push_back({s - p, true});
        }
        out.push_back({last - p, false});  // nothing free in reach: move on
    }

private:
    bool prefer_far_;
};

SEQALLOC_POLICY_PLUGIN(Lazy, "lazy", "1.0.0")
