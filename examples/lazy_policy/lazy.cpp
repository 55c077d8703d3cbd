// An example policy built out of the seqalloc tree (docs/plugins.md walks through it).
// "Lazy": do the task on my own segment if it is free, else the farthest free task in
// reach (option prefer=near: the nearest), else move as far as allowed.
#include <algorithm>
#include <seqalloc/policy.hpp>

class Lazy final : public seqalloc::Policy {
public:
    static constexpr seqalloc::Option kOptions[] = {
        {.name = "prefer",
         .type = seqalloc::OptionType::choice,
         .fallback = "far",
         .choices = "far|near",
         .help = "which free task in reach comes first after my own segment's"},
    };

    explicit Lazy(const seqalloc::PolicyConfig& config)
        : prefer_far_(config.text("prefer") == "far") {}

    void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override {
        const int p = obs.position();
        const auto first = out.size();
        for (int s : obs.free_tasks_within_reach()) out.push_back({s - p, true});  // nearest first
        // My own segment's task stays first; the others farthest first unless prefer=near.
        const auto others = first + (out.size() > first && out[first].forward == 0 ? 1 : 0);
        if (prefer_far_) std::reverse(out.begin() + static_cast<std::ptrdiff_t>(others), out.end());
        if (obs.last_in_reach() > p)
            out.push_back({obs.last_in_reach() - p, false});  // nothing free: move on
    }

private:
    bool prefer_far_;
};

SEQALLOC_POLICY_PLUGIN(Lazy, "lazy", "1.0.0")
