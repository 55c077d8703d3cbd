// Stepper: a run driven decision by decision from outside (the Python environment's engine).
#include <catch2/catch.hpp>

#include "core/config/scenario_io.hpp"
#include "core/runtime/stepper.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;

namespace {

ScenarioDef small_case(const char* comm) {
    ScenarioDef def = default_scenario();
    def.model.segments = 60;
    set_scenario_key(def, "comm", comm);
    validate(def);
    return def;
}

// The action the policy ranks first (a hold when it ranks none), as the kernel would apply it.
Action first_choice(Policy& p, const Observation& obs) {
    ActionList out;
    p.rank(obs, out);
    return out.empty() ? Action{0, false} : out.front();
}

}  // namespace

TEST_CASE("greedy's actions through a Stepper give greedy's run, event for event", "[stepper]") {
    for (const char* comm : {"ideal", "chain", "aloha"}) {
        ScenarioDef def = small_case(comm);
        if (std::string(comm) == "aloha") {
            set_scenario_key(def, "loss_model", "bernoulli");
            set_scenario_key(def, "loss_rate", "0.2");
            validate(def);
        }
        auto greedy = test::greedy_library().create({});
        auto estimator = test::greedy_library().create({});
        for (std::uint64_t run = 0; run < 5; ++run) {
            const RunResult want = simulate_one(def, *greedy, run);
            Stepper s(def, estimator.get());
            s.reset(def.seed, run);
            std::uint64_t steps = 0;
            while (!s.ended()) {
                s.step(first_choice(*greedy, s.observation()));
                ++steps;
            }
            INFO(comm << " run " << run);
            CHECK(s.result().status == want.status);
            CHECK(s.result().completion_steps == want.completion_steps);
            CHECK(s.result().trace_hash == want.trace_hash);
            CHECK(s.result().decisions == want.decisions);
            CHECK(s.result().comm.stale_decisions == want.comm.stale_decisions);
            CHECK(steps == want.decisions);
        }
    }
}

TEST_CASE("the mask is what the engine accepts; rewards add up to the moves and the work",
          "[stepper]") {
    for (const char* comm : {"ideal", "chain"}) {
        ScenarioDef def = small_case(comm);
        def.model.robots = 4;
        auto estimator = test::greedy_library().create({});
        Rng rng = stream(7, 0, Purpose::policy);
        for (std::uint64_t run = 0; run < 20; ++run) {
            Stepper s(def, estimator.get());
            s.reset(def.seed, run);
            std::vector<std::int8_t> mask(static_cast<std::size_t>(s.actions()));
            double reward = 0;
            std::uint64_t refused = 0;
            while (!s.ended()) {
                s.mask(mask);
                const int i = static_cast<int>(rng.below(mask.size()));
                const std::uint64_t before = s.result().invalid_actions;
                s.step(Action::from_index(i));
                refused += mask[static_cast<std::size_t>(i)] ? 0 : 1;
                // The engine's own count of refused proposals moves exactly when the mask says no.
                REQUIRE((s.result().invalid_actions - before) ==
                        (mask[static_cast<std::size_t>(i)] ? 0u : 1u));
                for (double r : s.rewards()) reward += r;
            }
            REQUIRE(s.result().status == RunStatus::ok);
            CHECK(refused == s.result().invalid_actions);
            // Every robot walks n_s segments; every task's load is worked once.
            CHECK(reward == Approx(static_cast<double>(def.model.robots * def.model.segments +
                                                       s.result().total_load)));
        }
    }
}

TEST_CASE("without an estimator, actions that did not arrive are estimated as staying put",
          "[stepper]") {
    for (const char* comm : {"chain", "aloha"}) {
        ScenarioDef def = small_case(comm);
        set_scenario_key(def, "loss_model", "bernoulli");
        set_scenario_key(def, "loss_rate", "0.5");
        set_scenario_key(def, "max_tries", "1");
        validate(def);
        auto greedy = test::greedy_library().create({});
        std::uint64_t estimated = 0;
        for (std::uint64_t run = 0; run < 5; ++run) {
            Stepper s(def, nullptr);
            s.reset(def.seed, run);
            while (!s.ended()) s.step(first_choice(*greedy, s.observation()));
            CHECK(s.result().status == RunStatus::ok);
            estimated += s.result().comm.estimated_actions;
        }
        CHECK(estimated > 0);  // the estimator path ran
    }
}
