// A policy that throws in the middle of a run (or at creation with option fail_create=1).
#include <seqalloc/policy.hpp>
#include <stdexcept>
namespace {
class Throws final : public seqalloc::Policy {
public:
    explicit Throws(const seqalloc::PolicyConfig& c) : after_(c.get_int("after", 50)) {
        if (c.get("fail_create") == "1") throw std::runtime_error("refusing to start (fail_create=1)");
    }
    void begin_run(const seqalloc::RunContext&) override { n_ = 0; }
    void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override {
        if (++n_ > after_) throw std::runtime_error("deliberate failure");
        out.push_back({std::min(1, obs.segments() - obs.position()), false});
    }

private:
    int after_, n_ = 0;
};
}  // namespace
SEQALLOC_POLICY_PLUGIN(Throws, "throws", "0.0.1")
