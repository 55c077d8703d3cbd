// A policy that always holds: no run can finish, every run ends at the time cap (timeout).
#include <seqalloc/policy.hpp>
namespace {
class Idle final : public seqalloc::Policy {
public:
    explicit Idle(const seqalloc::PolicyConfig&) {}
    void rank(const seqalloc::Observation&, seqalloc::ActionList& out) override {
        out.push_back({0, false});
    }
};
}  // namespace
SEQALLOC_POLICY_PLUGIN(Idle, "idle", "0.0.1")
