// plugins/greedy — Algorithm 1 of the paper (§III), the baseline.
//
// A free robot takes the first free task within reach, from its own segment up to k
// ahead; when there is none it moves forward k segments (fewer at the end of the line).
// Connectivity is the engine's business: a hop that would break the chain is paused
// until the robot behind catches up, which is Algorithm 1's "stop and wait".
#include <seqalloc/policy.hpp>

namespace {

class Greedy final : public seqalloc::Policy {
public:
    explicit Greedy(const seqalloc::PolicyConfig&) {}

    void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override {
        const int p = obs.position();
        for (int s : obs.free_tasks_within_reach()) {
            out.push_back({s - p, true});
            return;
        }
        if (p < obs.segments()) out.push_back({obs.last_in_reach() - p, false});
    }
    // rank() reads nothing but the Observation: any grouping gives the same answers.
    bool rank_batch(std::span<const seqalloc::Observation* const> obs,
                    std::span<seqalloc::ActionList> out) override {
        for (std::size_t i = 0; i < obs.size(); ++i) rank(*obs[i], out[i]);
        return true;
    }
};

}  // namespace

SEQALLOC_POLICY_PLUGIN(Greedy, "greedy", "1.0.0")
