// Robot failures in the kernel (docs/model.md, "Robot failures"): every task done once or lost
// by a named robot, released tasks taken again, connectivity broken only by failures and mended
// only by moves, same-tick order, the all-failed end, determinism, and nothing changed without.
#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <set>

#include "core/config/scenario.hpp"
#include "core/kernel/decision_rounds.hpp"
#include "core/runtime/batch_runner.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

ScenarioDef small(int robots, int segments, int reach) {
    ScenarioDef d = default_scenario();
    d.model.robots = robots;
    d.model.segments = segments;
    d.comm_range = d.segment_length * reach;
    return d;
}

RunResult run_one(const ScenarioDef& d, Policy& policy, std::uint64_t run, EventObserver* obs,
                  Simulation* keep = nullptr) {
    const ScenarioInfo info = d.info();
    Simulation local(info);
    Simulation& sim = keep ? *keep : local;
    TaskField field;
    field.generate(info, d.seed, run);
    const KernelHost host;
    const RunContext ctx = sim.start(field, run_setup(d, run, {.host = &host}));
    return sim.run(policy, ctx, obs);
}

// Live robots' committed positions, sorted; the total excess of the gaps over k.
long long excess(const Simulation& sim) {
    std::vector<int> c;
    for (const RobotView& r : sim.robots())
        if (r.alive()) c.push_back(r.hop_target);
    std::sort(c.begin(), c.end());
    long long e = 0;
    for (std::size_t i = 1; i < c.size(); ++i) e += std::max(0, c[i] - c[i - 1] - sim.info().reach);
    return e;
}

// Checks the rules on every event and records what happened to each task.
class FailureChecker final : public EventObserver {
public:
    void on_event(const Simulation& sim, const Event& e) override {
        const long long now = excess(sim);
        const bool robot_event =
            e.type == EventType::robot_fail || e.type == EventType::robot_repair;
        if (now > excess_) {
            // A gap over k opens only at a failure or a repair (a robot rejoining far behind).
            CHECK(robot_event);
            ++widened;
        }
        if (now < excess_ && !robot_event) {
            // Narrowed by a move: some robot committed to a segment further on at this event.
            bool moved = false;
            for (std::size_t i = 0; i < sim.robots().size(); ++i)
                moved = moved || sim.robots()[i].hop_target > committed_[i];
            CHECK(moved);
            ++closed_by_move;
        }
        excess_ = now;
        committed_.clear();
        for (const RobotView& r : sim.robots()) committed_.push_back(r.hop_target);
        if (e.type == EventType::task_complete) ++done[e.arg];
        if (e.type == EventType::robot_fail) {
            failed.insert(e.robot);
            ++failures;
        }
        if (e.type == EventType::hop_arrive || e.type == EventType::task_complete)
            CHECK(sim.robots()[static_cast<std::size_t>(e.robot)].alive());  // dropped events
        // The tasks robots hold: each free task held by nobody, each held one by a live robot.
        for (std::size_t s = 1; s < sim.tasks().size(); ++s) {
            const TaskView& t = sim.tasks()[s];
            if (t.status == TaskStatus::assigned) {
                REQUIRE(t.holder >= 0);
                CHECK(sim.robots()[static_cast<std::size_t>(t.holder)].alive());
                if (released.count(static_cast<int>(s))) ++retaken[static_cast<int>(s)];
            }
        }
        for (const RobotView& r : sim.robots())
            if (!r.alive() && was_holding_[r.id] > 0) released.insert(was_holding_[r.id]);
        was_holding_.clear();
        for (const RobotView& r : sim.robots()) was_holding_[r.id] = r.task_segment;
    }
    void on_decision(const Simulation& sim, int robot, const Action&) override {
        CHECK(sim.robots()[static_cast<std::size_t>(robot)].alive());  // failed robots never decide
    }

    std::map<int, int> done;     // segment -> completions
    std::set<int> failed;        // robots that failed at least once
    std::set<int> released;      // segments a failed robot held
    std::map<int, int> retaken;  // released segment -> events it was held again
    int failures = 0, widened = 0, closed_by_move = 0;

private:
    long long excess_ = 0;
    std::vector<int> committed_;
    std::map<int, int> was_holding_;
};

}  // namespace

TEST_CASE(
    "every task is done exactly once or lost by a robot that failed; released tasks are "
    "taken again; gaps over k open only at failures and close only by moves") {
    const auto policy = greedy_library().create(PolicyConfig{});
    RandomPolicy random;
    int released = 0, retaken = 0, lost = 0, runs_failed = 0, widened = 0, closed = 0;
    for (int variant = 0; variant < 8; ++variant) {
        ScenarioDef d = small(3 + variant % 4, 40 + 10 * variant, 2 + variant % 3);
        d.failure.mtbf = 60 + 40 * variant;
        if (variant % 2 == 1) d.failure.repair = 15;
        if (variant % 4 == 3) d.failure.work = FailureWork::kept;
        for (std::uint64_t run = 0; run < 12; ++run) {
            Policy& p = run % 3 == 2 ? static_cast<Policy&>(random) : *policy;
            FailureChecker check;
            Simulation sim(d.info());
            const RunResult r = run_one(d, p, run, &check, &sim);
            REQUIRE(r.status != RunStatus::timeout);
            REQUIRE(r.status != RunStatus::stalled);
            CHECK(r.failure.failures == static_cast<std::uint64_t>(check.failures));
            int n_lost = 0;
            for (int s = 1; s <= d.model.segments; ++s) {
                const TaskView& t = sim.tasks()[static_cast<std::size_t>(s)];
                if (t.status == TaskStatus::lost) {
                    ++n_lost;
                    CHECK(check.done[s] == 0);
                    CHECK(check.failed.count(t.holder) == 1);  // named: a robot that failed
                    CHECK(d.failure.repair == 0);              // a repair due keeps tasks
                } else {
                    CHECK(t.status == TaskStatus::done);
                    CHECK(check.done[s] == 1);
                }
            }
            CHECK(n_lost == r.failure.tasks_lost);
            CHECK(r.tasks_done + n_lost == d.model.segments);
            CHECK((r.status == RunStatus::failed) == (n_lost > 0));
            if (d.failure.work == FailureWork::kept) CHECK(r.failure.work_lost_steps == 0);
            released += static_cast<int>(check.released.size());
            retaken += static_cast<int>(check.retaken.size());
            lost += n_lost;
            runs_failed += r.status == RunStatus::failed;
            widened += check.widened;
            closed += check.closed_by_move;
        }
    }
    // The sample exercised every path.
    CHECK(released > 20);
    CHECK(retaken > 10);
    CHECK(lost > 0);
    CHECK(runs_failed > 0);
    CHECK(widened > 0);
    CHECK(closed > 0);
}

TEST_CASE("with failures off the run is the run it was: same trace as without a plan") {
    const auto policy = greedy_library().create(PolicyConfig{});
    const ScenarioDef d = default_scenario();  // mtbf 0, failures none
    REQUIRE_FALSE(d.failure.on());
    for (std::uint64_t run = 0; run < 5; ++run) {
        const RunResult with_plan = run_one(d, *policy, run, nullptr);
        TaskField field;
        field.generate(d.info(), d.seed, run);
        Simulation sim(d.info());
        const KernelHost host;
        const RunResult without =
            sim.run(*policy, sim.start(field, WithoutPlan(run_setup(d, run, {.host = &host}))));
        CHECK(with_plan.trace_hash == without.trace_hash);
        CHECK(with_plan.completion_steps == without.completion_steps);
        CHECK(with_plan.failure.failures == 0);
    }
}

TEST_CASE("every robot failed for good: status failed, every task not done lost, no hang") {
    const auto policy = greedy_library().create(PolicyConfig{});
    ScenarioDef d = small(4, 60, 4);
    d.failure.scripted = "10:0, 10:1, 10:2, 10:3";
    validate(d);
    Simulation sim(d.info());
    const RunResult r = run_one(d, *policy, 0, nullptr, &sim);
    CHECK(r.status == RunStatus::failed);
    CHECK(r.completion_steps == 10.0);
    CHECK(r.failure.failures == 4);
    CHECK(r.failure.tasks_lost == d.model.segments - r.tasks_done);
    CHECK(r.tasks_done < d.model.segments);
    for (const RobotView& rv : sim.robots()) CHECK(rv.activity == Activity::failed);
    // With a repair due the run waits for it, and finishes.
    d.failure.repair = 5;
    const RunResult back = run_one(d, *policy, 0, nullptr);
    CHECK(back.status == RunStatus::ok);
    CHECK(back.failure.repairs == 4);
    CHECK(back.failure.tasks_lost == 0);
    CHECK(back.tasks_done == d.model.segments);
}

TEST_CASE("a failure at the tick of another event comes after it, several in list order") {
    const auto policy = greedy_library().create(PolicyConfig{});
    ScenarioDef d = small(5, 80, 4);
    // A task completion of the failure-free run: (tick, robot).
    struct Finder final : EventObserver {
        Tick at = -1;
        int robot = -1, segment = -1;
        void on_event(const Simulation& sim, const Event& e) override {
            if (at < 0 && e.type == EventType::task_complete && sim.now() > 50 * kTicksPerStep) {
                at = e.time;
                robot = e.robot;
                segment = e.arg;
            }
        }
    } find;
    run_one(d, *policy, 3, &find);
    REQUIRE(find.at > 0);
    REQUIRE(find.at % kTicksPerStep == 0);  // whole steps: a failure can be scripted on it
    const int other = (find.robot + 1) % 5;
    d.failure.scripted =
        fmt::format("{}:{}, {}:{}", to_steps(find.at), find.robot, to_steps(find.at), other);
    struct Order final : EventObserver {
        std::vector<int> failed;
        int done_by = -1, segment = -1;
        void on_event(const Simulation&, const Event& e) override {
            if (e.type == EventType::robot_fail) failed.push_back(e.robot);
            if (e.type == EventType::task_complete && e.arg == segment) done_by = e.robot;
        }
    } order;
    order.segment = find.segment;
    const RunResult a = run_one(d, *policy, 3, &order);
    CHECK(order.done_by == find.robot);  // completed before its robot failed at that tick
    REQUIRE(order.failed.size() == 2);
    CHECK(order.failed[0] == find.robot);  // the list's order
    CHECK(order.failed[1] == other);
    const RunResult b = run_one(d, *policy, 3, nullptr);
    CHECK(a.trace_hash == b.trace_hash);
    // The reverse list is another (equally reproducible) run.
    d.failure.scripted =
        fmt::format("{}:{}, {}:{}", to_steps(find.at), other, to_steps(find.at), find.robot);
    Order reverse;
    reverse.segment = find.segment;
    run_one(d, *policy, 3, &reverse);
    REQUIRE(reverse.failed.size() == 2);
    CHECK(reverse.failed[0] == other);
}

TEST_CASE(
    "failures are drawn from their own stream: the same for every policy, and runs are "
    "bit-identical for 0, 1 and 2 threads") {
    ScenarioDef d = small(5, 120, 4);
    d.failure.mtbf = 300;
    d.failure.repair = 30;
    // Failure times do not depend on the policy: record them under two policies.
    struct Times final : EventObserver {
        std::vector<std::pair<Tick, int>> first;  // each robot's first failure
        std::set<int> seen;
        void on_event(const Simulation&, const Event& e) override {
            if (e.type == EventType::robot_fail && seen.insert(e.robot).second)
                first.emplace_back(e.time, e.robot);
        }
    };
    const auto greedy = greedy_library().create(PolicyConfig{});
    RandomPolicy random;
    std::size_t compared = 0;
    for (std::uint64_t run = 0; run < 5; ++run) {
        Times a, b;
        run_one(d, *greedy, run, &a);
        run_one(d, random, run, &b);
        // The random policy takes longer: more robots fail before its end. Up to the shorter
        // run's end the failures are the same.
        const std::size_t n = std::min(a.first.size(), b.first.size());
        CHECK(std::equal(a.first.begin(), a.first.begin() + static_cast<long>(n), b.first.begin()));
        compared += n;
    }
    CHECK(compared >= 10);
    PolicySpec spec;
    spec.library = &greedy_library();
    std::vector<Job> jobs;
    for (std::uint64_t r = 0; r < 60; ++r) jobs.push_back(Job{0, 0, r});
    const auto zero = run_jobs({d}, {spec}, 0, jobs);
    const auto two = run_jobs({d}, {spec}, 2, jobs);
    REQUIRE(zero.size() == two.size());
    std::uint64_t failures = 0;
    for (std::size_t i = 0; i < zero.size(); ++i) {
        CHECK(zero[i].result.trace_hash == two[i].result.trace_hash);
        CHECK(zero[i].result.failure.failures == two[i].result.failure.failures);
        CHECK(zero[i].result.completion_steps == two[i].result.completion_steps);
        failures += zero[i].result.failure.failures;
    }
    CHECK(failures > 30);
}

TEST_CASE("policies see a failed robot in the Observation and the helpers leave it out") {
    ScenarioDef d = small(4, 50, 3);
    d.failure.scripted = "5:1";
    struct Seer final : Policy {
        int saw_failed = 0;
        void rank(const Observation& obs, ActionList& out) override {
            for (const RobotView& r : obs.robots)
                if (!r.alive()) {
                    ++saw_failed;
                    for (int n = 1; n <= 3; ++n) {
                        const RobotView* b = obs.nearest_behind(n);
                        const RobotView* a = obs.nearest_ahead(n);
                        CHECK((b == nullptr || b->alive()));
                        CHECK((a == nullptr || a->alive()));
                    }
                }
            for (int s : obs.free_tasks_within_reach()) out.push_back({s - obs.position(), true});
            out.push_back({obs.last_in_reach() - obs.position(), false});
        }
    } seer;
    const RunResult r = run_one(d, seer, 0, nullptr);
    CHECK(r.failure.failures == 1);
    CHECK(seer.saw_failed > 0);
}

TEST_CASE("scenario keys: failure keys parse, check and stay out of the identity when off") {
    ScenarioDef d = default_scenario();
    const std::string before = d.hash();
    for (const auto& [k, v] : d.params()) CHECK_FALSE(is_failure_key(k));
    d.failure.scripted = "120:3, 400:1";
    validate(d);
    CHECK(d.hash() != before);
    const auto plan = make_plan(d.failure, d.model.robots);
    REQUIRE(plan.scripted.size() == 2);
    CHECK(plan.scripted[0].at == 120 * kTicksPerStep);
    CHECK(plan.scripted[0].robot == 3);
    CHECK(plan.scripted[1].robot == 1);
    d.failure.scripted = "120:5";  // 5 robots: ids 0..4
    CHECK_THROWS_WITH(validate(d), Catch::Contains("robot id in [0, 4]"));
    d.failure.scripted = "abc";
    CHECK_THROWS_WITH(validate(d), Catch::Contains("time:robot"));
    d.failure.scripted = "-1:0";
    CHECK_THROWS_WITH(validate(d), Catch::Contains("time in [0, 1e+09]"));
    d.failure.scripted = "none";
    d.failure.repair = 1e-4;
    CHECK_THROWS_WITH(validate(d), Catch::Contains("repair"));
}

TEST_CASE(
    "a sandbox restored after failures ends: lost tasks and failed robots carried over, "
    "and failures assumed at a rate (Sandbox::assume_failures)") {
    const auto policy = greedy_library().create(PolicyConfig{});
    ScenarioDef d = small(5, 80, 4);
    d.failure.scripted = "0:0, 20:3";  // robot 0 fails on its first task at step 0: lost
    const ScenarioInfo info = d.info();
    TaskField field;
    field.generate(info, d.seed, 2);
    const KernelHost host;
    Simulation live(info);
    live.start(field, run_setup(d, 2, {.host = &host}));
    policy->begin_run(run_context(live, d.seed, 2, &host));
    REQUIRE(live.advance(*policy, 40 * kTicksPerStep));
    int lost = 0;
    for (const TaskView& t : live.tasks()) lost += t.status == TaskStatus::lost;
    REQUIRE(lost > 0);
    const Observation obs = observe(live);
    Simulation box(info);
    box.restore(obs, field, ideal_rounds());
    const RunResult r = box.run(*policy, run_context(box, d.seed, 2, &host));
    CHECK(r.status == RunStatus::failed);  // ends: the lost tasks count as such
    CHECK(r.failure.tasks_lost == lost);
    CHECK(r.tasks_done + r.failure.tasks_lost == d.model.segments);
    CHECK(r.hold_steps >= 0);
    for (int i : {0, 3}) CHECK_FALSE(box.robots()[static_cast<std::size_t>(i)].alive());
    // The same sandbox expecting failures: the live robots fail too, for good; it still ends.
    Simulation risky(info);
    risky.restore(obs, field, ideal_rounds());
    Rng rng(7);
    risky.assume_failures(200.0 * kTicksPerStep, rng);
    const RunResult f = risky.run(*policy, run_context(risky, d.seed, 2, &host));
    CHECK(f.failure.failures > 0);
    CHECK(f.status == RunStatus::failed);
    CHECK(f.tasks_done + f.failure.tasks_lost == d.model.segments);
    CHECK(f.hold_steps >= 0);
    // Through the host as a policy sees it: clones share the assumed lifetimes (CRN).
    Rng a(11);
    auto world = host.make_sandbox(obs, a);
    REQUIRE(world->assume_failures(200.0, a));
    auto twin = world->clone();
    world->advance(*policy, 1e6);
    twin->advance(*policy, 1e6);
    CHECK(world->ended());
    CHECK(world->now_steps() == twin->now_steps());
}
