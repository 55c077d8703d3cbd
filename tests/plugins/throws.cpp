// A policy that throws in the middle of a run (or at creation with option fail_create=1).
#include <seqalloc/policy.hpp>
#include <stdexcept>
namespace {
class Throws final : public seqalloc::Policy {
public:
    static constexpr seqalloc::Option kOptions[] = {
        {.name = "after",
         .type = seqalloc::OptionType::integer,
         .fallback = "50",
         .lo = 0,
         .hi = 1e9,
         .help = "decisions before the deliberate failure"},
        {.name = "fail_create",
         .type = seqalloc::OptionType::boolean,
         .fallback = "0",
         .help = "fail at creation"},
    };
    explicit Throws(const seqalloc::PolicyConfig& c) : after_(c.integer("after")) {
        if (c.boolean("fail_create")) throw std::runtime_error("refusing to start (fail_create=1)");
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
