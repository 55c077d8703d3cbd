// One way to start a run (run_setup, core/runtime/run_setup.hpp), one way to step it
// (NextDecision, core/kernel/next_decision.hpp), and what an action still earns
// (Simulation::finish_action, the terminal value of a sandbox).
#include <catch2/catch.hpp>

#include <type_traits>

#include "core/config/scenario_io.hpp"
#include "core/kernel/next_decision.hpp"
#include "core/kernel/policy_streams.hpp"
#include "core/runtime/run_setup.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

// No site fills a RunSetup by hand: the constructors are protected, so RunSetup{...} and {}
// do not compile; a RunStart owns the plan its `failures` points to, so it is not copied.
static_assert(!std::is_aggregate_v<RunSetup>);
static_assert(!std::is_default_constructible_v<RunSetup>);
static_assert(!std::is_copy_constructible_v<RunSetup>);
static_assert(!std::is_copy_constructible_v<RunStart>);
static_assert(!std::is_move_constructible_v<RunStart>);

namespace {

ScenarioDef with_keys(ScenarioDef d,
                      std::initializer_list<std::pair<const char*, const char*>> kv) {
    for (const auto& [k, v] : kv) set_scenario_key(d, k, v);
    validate(d);
    return d;
}

std::uint64_t first_draw(Rng rng) {
    return rng.next_u64();
}

}  // namespace

TEST_CASE("run_setup: a scenario with robot failures starts its runs with its failure plan") {
    ScenarioDef d = with_keys(
        default_scenario(),
        {{"failures", "30:1, 80:2"}, {"mtbf", "400"}, {"repair", "20"}, {"failure_work", "kept"}});
    d.model.segments = 80;
    const FailurePlan want = make_plan(d.failure, d.model.robots);
    const RunStart s = run_setup(d, 3);
    REQUIRE(s.failures == &s.plan());
    CHECK(s.plan().on());
    CHECK(s.plan().mtbf_ticks == want.mtbf_ticks);
    CHECK(s.plan().repair_ticks == want.repair_ticks);
    CHECK(s.plan().keep_work);
    REQUIRE(s.plan().scripted.size() == 2);
    CHECK((s.plan().scripted[1].at == want.scripted[1].at && s.plan().scripted[1].robot == 2));
    // And the kernel runs it: robots fail, unlike the same run without a plan.
    auto greedy = greedy_library().create({});
    TaskField field;
    field.generate(d.info(), d.seed, 3);
    Simulation sim(d.info());
    const RunResult with = sim.run(*greedy, sim.start(field, run_setup(d, 3)));
    const RunResult without = sim.run(*greedy, sim.start(field, WithoutPlan(run_setup(d, 3))));
    CHECK(with.failure.failures >= 2);
    CHECK(without.failure.failures == 0);
    CHECK(with.trace_hash != without.trace_hash);
    // Off: a plan that is off (the kernel runs it as none).
    const RunStart off = run_setup(default_scenario(), 3);
    CHECK(off.failures == &off.plan());
    CHECK_FALSE(off.plan().on());
}

TEST_CASE("run_setup: the seed, the run and the communication of the scenario; overrides named") {
    ScenarioDef d = with_keys(default_scenario(), {{"comm", "chain"}, {"hop_delay", "0.2"}});
    d.seed = 11;
    const KernelHost host;
    auto est = greedy_library().create({});
    const RunStart s = run_setup(d, 4);
    CHECK(s.seed == 11);
    CHECK(s.run == 4);
    CHECK(s.comm.mode == comm::CommMode::chain);
    CHECK(s.comm.hop_delay == d.comm.hop_delay);
    CHECK(s.host == nullptr);
    CHECK(s.estimator == nullptr);
    const RunStart o = run_setup(d, 4, {.seed = 5, .host = &host, .estimator = est.get()});
    CHECK(o.seed == 5);
    CHECK(o.run == 4);
    CHECK(o.host == &host);
    CHECK(o.estimator == est.get());
    // The run's streams are those of (seed, run), not (run, seed) nor another run's.
    TaskField field;
    field.generate(d.info(), d.seed, 4);
    Simulation sim(d.info());
    const RunContext ctx = sim.start(field, run_setup(d, 4, {.host = &host}));
    CHECK(ctx.host == &host);
    CHECK(first_draw(ctx.rng) == first_draw(policy_stream(11, 4, Purpose::policy)));
    CHECK(first_draw(ctx.rng) != first_draw(policy_stream(4, 11, Purpose::policy)));
    CHECK(first_draw(ctx.rng) != first_draw(policy_stream(11, 5, Purpose::policy)));
    const RunContext other = sim.start(field, run_setup(d, 4, {.seed = 5}));
    CHECK(first_draw(other.rng) == first_draw(policy_stream(5, 4, Purpose::policy)));
    // bare(): a run of no scenario, nothing but its streams.
    const RunSetup b = RunSetup::bare(7, 2);
    CHECK((b.seed == 7 && b.run == 2 && b.host == nullptr && b.estimator == nullptr));
    CHECK((b.failures == nullptr && b.comm.mode == comm::CommMode::ideal));
}

TEST_CASE("NextDecision: deciding each pending robot by a policy is the policy's own run") {
    // Ideal, and chain with an estimator (the live decisions are the only ones from outside).
    for (const char* mode : {"ideal", "chain"}) {
        const ScenarioDef d =
            std::string(mode) == "ideal"
                ? default_scenario()
                : with_keys(default_scenario(), {{"comm", mode}, {"hop_delay", "0.3"}});
        auto greedy = greedy_library().create({});
        auto est_a = greedy_library().create({}), est_b = greedy_library().create({});
        const KernelHost host;
        for (std::uint64_t run = 0; run < 3; ++run) {
            TaskField field;
            field.generate(d.info(), d.seed, run);
            Simulation ref(d.info());
            const RunResult want = ref.run(
                *greedy,
                ref.start(field, run_setup(d, run, {.host = &host, .estimator = est_a.get()})));
            Simulation sim(d.info());
            greedy->begin_run(
                sim.start(field, run_setup(d, run, {.host = &host, .estimator = est_b.get()})));
            NextDecision next(sim);
            next.begin();
            std::uint64_t decisions = 0;
            while (next.reach()) {
                REQUIRE(next.robot() == next.observation().self);
                REQUIRE(sim.robots()[static_cast<std::size_t>(next.robot())].activity ==
                        Activity::deciding);
                next.decide(*greedy);
                ++decisions;
            }
            INFO(mode << " run " << run);
            CHECK(next.robot() == -1);
            CHECK_FALSE(next.pending());
            CHECK(sim.result().trace_hash == want.trace_hash);
            CHECK(sim.result().completion_steps == want.completion_steps);
            CHECK(decisions == want.decisions);
        }
    }
}

TEST_CASE("NextDecision::reach(until) stops at until; going on from there is the same run") {
    ScenarioDef d = default_scenario();
    d.model.segments = 60;
    auto greedy = greedy_library().create({});
    TaskField field;
    field.generate(d.info(), d.seed, 1);
    const RunResult want = run_with(d, field, *greedy, 1, nullptr);
    Simulation sim(d.info());
    const KernelHost host;
    greedy->begin_run(sim.start(field, run_setup(d, 1, {.host = &host})));
    NextDecision next(sim);
    next.begin();
    int stops = 0;
    for (Tick until = 7 * kTicksPerStep + 3; !sim.ended(); until += 7 * kTicksPerStep + 3) {
        while (next.reach(until)) next.decide(*greedy);
        if (sim.ended()) break;
        REQUIRE(sim.now() == until);  // nothing left up to it, and time stands there
        REQUIRE(next.robot() == -1);
        ++stops;
    }
    CHECK(stops > 10);
    CHECK(sim.result().trace_hash == want.trace_hash);
    CHECK(sim.result().completion_steps == want.completion_steps);
}

TEST_CASE("Simulation::finish_action: what an action still earns is what its end brings") {
    // One robot (nobody pauses it): stopped inside each action, what finish_action says is left
    // is the progress (segments moved, units worked) it makes until it decides next, and the
    // views it writes are the robot and its task as they are then.
    ScenarioDef d = default_scenario();
    d.model.robots = 1;
    d.model.segments = 40;
    auto greedy = greedy_library().create({});
    TaskField field;
    field.generate(d.info(), d.seed, 0);
    Simulation sim(d.info());
    greedy->begin_run(sim.start(field, run_setup(d, 0)));
    NextDecision next(sim);
    next.begin();
    int checked = 0, with_task = 0;
    while (next.reach()) {
        next.decide(*greedy);
        if (next.reach(sim.now() + 2 * kTicksPerStep + 1) || sim.ended()) continue;
        std::vector<RobotView> robots(sim.robots().begin(), sim.robots().end());
        std::vector<TaskView> tasks(sim.tasks().begin(), sim.tasks().end());
        const int task = robots[0].task_segment;
        const double rest = sim.finish_action(0, robots, tasks);
        const double before = sim.progress_at(sim.now());
        if (!next.reach()) break;  // ended: finished, nothing pending
        INFO("decision at " << sim.now() << " task " << task);
        CHECK(sim.progress_at(sim.now()) - before == Approx(rest).margin(1e-9));
        CHECK(robots[0].position == sim.robots()[0].position);
        CHECK(robots[0].action_target == sim.robots()[0].position);
        CHECK(robots[0].activity == Activity::deciding);
        CHECK(robots[0].task_segment == -1);
        if (task >= 0) {
            const auto t = static_cast<std::size_t>(task);
            CHECK(tasks[t].status == TaskStatus::done);
            CHECK(tasks[t].done_load == sim.tasks()[t].done_load);
            ++with_task;
        }
        ++checked;
    }
    CHECK(checked > 5);
    CHECK(with_task > 3);
    // A finished robot earns nothing more, and its views stay as they are.
    REQUIRE(sim.ended());
    std::vector<RobotView> robots(sim.robots().begin(), sim.robots().end());
    std::vector<TaskView> tasks(sim.tasks().begin(), sim.tasks().end());
    CHECK(sim.finish_action(0, robots, tasks) == 0);
    CHECK(robots[0].activity == Activity::finished);
}
