// Sandboxes (seqalloc/host.hpp): a copy of the world built from an Observation must
// behave like the real run when the priors are exact (α = 0, p_lek = 0), and must not
// depend on the hidden loads of unfinished tasks.
#include <catch2/catch.hpp>
#include <seqalloc/host.hpp>

#include "core/config/scenario.hpp"
#include "core/runtime/batch_runner.hpp"
#include "core/runtime/host_impl.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {
// Greedy, but at every decision also plays the rest of the run in a sandbox.
class Forecaster final : public Policy {
public:
    explicit Forecaster(Policy& base) : base_(base) {}
    void begin_run(const RunContext& ctx) override {
        host_ = ctx.host;
        rng_ = ctx.rng;
    }
    void rank(const Observation& obs, ActionList& out) override {
        base_.rank(obs, out);
        if (out.empty() || forecasts.size() > 400) return;
        auto box = host_->make_sandbox(obs, rng_);
        auto copy = box->clone();
        REQUIRE(copy->force(obs.self, out.front()) == Rejection::none);
        copy->advance(base_, 1e9);
        REQUIRE(copy->ended());
        forecasts.push_back(copy->now_steps());
    }
    std::vector<double> forecasts;

private:
    Policy& base_;
    const Host* host_ = nullptr;
    Rng rng_;
};
}  // namespace

TEST_CASE("with exact priors a sandbox forecasts the real completion time at every decision") {
    auto greedy = greedy_library().create({});
    for (int robots : {2, 5, 8}) {
        ScenarioDef d = default_scenario();
        d.model.segments = 120;
        d.model.alpha = 0;
        d.model.p_leak = 0;
        d.model.robots = robots;
        Forecaster f(*greedy);
        const RunResult real = simulate_one(d, f, 3);
        REQUIRE(real.status == RunStatus::ok);
        REQUIRE(f.forecasts.size() > 50);
        for (double c : f.forecasts) REQUIRE(c == real.completion_steps);
    }
}

TEST_CASE("sandbox reward counts segments moved and task units done") {
    auto greedy = greedy_library().create({});
    ScenarioDef d = default_scenario();
    d.model.segments = 60;
    d.model.alpha = 0;
    d.model.p_leak = 0;
    const ScenarioInfo info = d.info();
    Simulation sim(info);
    TaskField field;
    field.generate(info, d.seed, 0);
    sim.start(field, run_setup(d, 0));
    const KernelHost host;
    Rng rng(1);
    auto box = host.make_sandbox(observe(sim), rng);
    const double reward = box->advance(*greedy, 1e9);
    // Over a whole run every segment is walked by every robot and every unit of work is done.
    CHECK(reward == Approx(d.model.segments * d.model.robots + static_cast<double>(field.total())));
}

TEST_CASE("a sandbox never reads the hidden loads of unfinished tasks") {
    ScenarioDef d = default_scenario();
    d.model.segments = 50;
    const ScenarioInfo info = d.info();
    TaskField a, b;
    a.generate(info, 1, 0);
    b = a;
    for (std::size_t s = 1; s < b.load.size(); ++s)
        b.load[s] += 17;  // different truth, nothing done yet
    Simulation sa(info), sb(info);
    sa.start(a, run_setup(d, 0));
    sb.start(b, run_setup(d, 0));
    const KernelHost host;
    Rng ra(9), rb(9);
    auto greedy = greedy_library().create({});
    auto xa = host.make_sandbox(observe(sa), ra);
    auto xb = host.make_sandbox(observe(sb), rb);
    CHECK(xa->advance(*greedy, 1e9) == xb->advance(*greedy, 1e9));
    CHECK(xa->now_steps() == xb->now_steps());
}

TEST_CASE("advance_all gives the results of advancing each sandbox alone, batched or not") {
    // Greedy offers rank_batch (the boxes advance side by side, their decisions ranked together);
    // Unbatched and an old-ABI plugin (wrapped by the loader) do not (one by one).
    auto greedy = greedy_library().create({});
    Unbatched plain(*greedy);
    PolicyLibrary old = PolicyLibrary::open(std::string(SEQALLOC_TEST_BUILD_DIR) +
                                            "/test-plugins/test_plugin_old_abi.so");
    CHECK_FALSE(old.has_rank_batch());
    CHECK(greedy_library().has_rank_batch());
    auto legacy = old.create({});
    CHECK_FALSE(legacy->rank_batch({}, {}));
    CHECK(greedy->rank_batch({}, {}));
    ScenarioDef d = default_scenario();
    const ScenarioInfo info = d.info();
    Simulation sim(info);
    TaskField field;
    field.generate(info, d.seed, 0);
    sim.start(field, run_setup(d, 0));
    const KernelHost host;
    for (double steps : {1.0, 4.0, 32.0, 1e12}) {
        INFO("steps " << steps);
        auto a = rollout_trials(host, sim, 4, 7), b = rollout_trials(host, sim, 4, 7);
        auto c = rollout_trials(host, sim, 4, 7), e = rollout_trials(host, sim, 4, 7);
        std::vector<double> alone;
        for (auto& t : c) alone.push_back(t->advance(*greedy, steps));
        for (auto& t : c) alone.push_back(t->now_steps());
        CHECK(advance_all(host, a, *greedy, steps) == alone);
        CHECK(advance_all(host, b, plain, steps) == alone);
        std::vector<double> legacy_alone;
        for (auto& t : e) legacy_alone.push_back(t->advance(*legacy, steps));
        auto f = rollout_trials(host, sim, 4, 7);
        for (auto& t : e) legacy_alone.push_back(t->now_steps());
        CHECK(advance_all(host, f, *legacy, steps) == legacy_alone);
        // The boxes go on as if advanced alone: a second advance agrees too.
        alone.clear();
        for (auto& t : c) alone.push_back(t->advance(*greedy, 8.0));
        for (auto& t : c) alone.push_back(t->now_steps());
        CHECK(advance_all(host, a, *greedy, 8.0) == alone);
    }
}
