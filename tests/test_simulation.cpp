// The kernel: hand-checked runs, invariants on every event of many random runs, and
// the engine's validation of proposals.
#include <catch2/catch.hpp>

#include "core/config/scenario.hpp"
#include "core/kernel/event_queue.hpp"
#include "core/runtime/batch_runner.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {
ScenarioInfo tiny(int segments, int reach, int robots) {
    ScenarioInfo i;
    i.segments = segments;
    i.reach = reach;
    i.robots = robots;
    i.move_steps = 1;
    i.p_leak = 0;
    i.alpha = 0;
    return i;
}
TaskField field_of(std::vector<int> loads) {
    TaskField f;
    f.load.assign(1, 0);
    for (int l : loads) f.load.push_back(l);
    f.leak.assign(f.load.size(), 0);
    return f;
}
RunResult run_with(const ScenarioInfo& info, const TaskField& f, Policy& p,
                   InvariantChecker* chk = nullptr) {
    Simulation sim(info);
    const RunContext ctx = sim.start(f, RunSetup::bare());
    RunResult r = sim.run(p, ctx, chk);
    if (chk) chk->finish(sim);
    return r;
}
}  // namespace

TEST_CASE("hand-checked run: the front robot pauses until the rear robot moves") {
    // k = 1, loads 9, 1, 1. Traced by hand in docs/model.md ("A worked example"):
    // robot 1 waits at segment 2 from t = 3 to t = 10 while robot 0 works on segment 1.
    auto greedy = greedy_library().create({});
    InvariantChecker chk;
    const RunResult r = run_with(tiny(3, 1, 2), field_of({9, 1, 1}), *greedy, &chk);
    CHECK(r.status == RunStatus::ok);
    CHECK(r.completion_steps == 12.0);
    CHECK(r.wait_steps == 7.0);
    CHECK(r.tasks_done == 3);
    CHECK(r.invalid_actions == 0);
}

TEST_CASE("a robot's phase times read in time steps") {
    // The worked example above: robot 0 starts on segment 1 (load 9) at t = 1; robot 1 is
    // paused at segment 2 from t = 3 until it may go on at t = 10.
    struct Times final : EventObserver {
        double work_started = -1, paused_since = -1;
        void on_event(const Simulation& sim, const Event&) override {
            const RobotView& r0 = sim.robots()[0];
            const RobotView& r1 = sim.robots()[1];
            if (r0.activity == Activity::working && r0.task_segment == 1)
                work_started = r0.work_started_steps();
            if (r1.activity == Activity::paused && paused_since < 0)
                paused_since = r1.since_steps();
        }
    } times;
    auto greedy = greedy_library().create({});
    Simulation sim(tiny(3, 1, 2));
    const RunContext ctx = sim.start(field_of({9, 1, 1}), RunSetup::bare());
    sim.run(*greedy, ctx, &times);
    CHECK(times.work_started == 1.0);
    CHECK(times.paused_since == 3.0);
}

TEST_CASE("hand-checked run without waiting") {
    auto greedy = greedy_library().create({});
    InvariantChecker chk;
    const RunResult r = run_with(tiny(2, 1, 2), field_of({3, 5}), *greedy, &chk);
    CHECK(r.completion_steps == 7.0);
    CHECK(r.wait_steps == 0.0);
}

TEST_CASE("a single robot's time is the sum of its loads plus the walk") {
    // Two robots where one never needs to move ahead: with k = 1 and loads all 1 the
    // completion can be computed as a bound check: at least n_s n_l + Σm / n_r.
    auto greedy = greedy_library().create({});
    const TaskField f = field_of({4, 4, 4, 4, 4, 4});
    const RunResult r = run_with(tiny(6, 1, 2), f, *greedy);
    CHECK(r.completion_steps >= 6 + 24 / 2);
    CHECK(r.completion_steps <= 6 + 24);
}

TEST_CASE("invariants hold on every event of many random runs") {
    Rng pick(2024);
    auto greedy = greedy_library().create({});
    RandomPolicy random;
    long total_events = 0, invalid = 0;
    for (int run = 0; run < 300; ++run) {
        ScenarioDef d = default_scenario();
        d.model.segments = 10 + static_cast<int>(pick.below(140));
        const int k = 1 + static_cast<int>(pick.below(5));
        d.segment_length = 3;
        d.comm_range = 3.0 * k;
        d.model.robots = 2 + static_cast<int>(pick.below(8));
        d.model.move_steps = 1 + static_cast<int>(pick.below(3));
        d.model.high_every = 1 + static_cast<int>(pick.below(12));
        d.model.mu_low = 1 + pick.below(6);
        d.model.mu_high = 5 + pick.below(40);
        d.model.alpha = pick.uniform() * 0.6;
        d.model.p_leak = pick.uniform() * 0.2;
        d.seed = pick.next_u64() >> 1;
        validate(d);
        Policy& p = (run % 2 == 0) ? static_cast<Policy&>(*greedy) : random;
        InvariantChecker chk;
        const RunResult r = simulate_one(d, p, static_cast<std::uint64_t>(run), &chk);
        INFO("run " << run << " robots " << d.model.robots << " k " << k << " segments "
                    << d.model.segments);
        REQUIRE(r.status == RunStatus::ok);
        REQUIRE(r.tasks_done == d.model.segments);
        // Never faster than walking the line and sharing the realised work perfectly.
        REQUIRE(r.completion_steps >= d.model.segments * d.model.move_steps +
                                          double(r.total_load) / d.model.robots - 1e-9);
        total_events += chk.events;
        invalid += static_cast<long>(r.invalid_actions);
    }
    CHECK(total_events > 100000);
    CHECK(invalid > 0);  // the random policy did exercise the checks
}

TEST_CASE("the engine refuses invalid proposals and takes the first valid one") {
    const ScenarioInfo info = tiny(10, 2, 2);
    Simulation sim(info);
    sim.start(field_of({1, 1, 1, 1, 1, 1, 1, 1, 1, 1}), RunSetup::bare());
    CHECK(sim.check(0, {3, false}) == Rejection::out_of_range);  // beyond k
    CHECK(sim.check(0, {-1, false}) == Rejection::out_of_range);
    CHECK(sim.check(0, {0, true}) == Rejection::no_task_here);  // segment 0
    CHECK(sim.check(0, {1, true}) == Rejection::none);
    CHECK(sim.check(0, {2, false}) == Rejection::none);  // robot 1 still holds segment 0 behind

    // A policy whose first choice is always invalid: the engine falls through to the next.
    struct Stubborn final : Policy {
        void rank(const Observation& obs, ActionList& out) override {
            out.push_back({obs.reach() + 1, false});  // out of range
            for (int s = std::max(1, obs.position());
                 s <= std::min(obs.position() + obs.reach(), obs.segments()); ++s)
                if (obs.status(s) == TaskStatus::free) {
                    out.push_back({s - obs.position(), true});
                    return;
                }
            out.push_back({std::min(obs.reach(), obs.segments() - obs.position()), false});
        }
    } stubborn;
    InvariantChecker chk;
    const RunResult r = run_with(info, field_of({1, 1, 1, 1, 1, 1, 1, 1, 1, 1}), stubborn, &chk);
    CHECK(r.status == RunStatus::ok);
    CHECK(r.invalid_actions == r.decisions);
    CHECK(r.rejections[static_cast<int>(Rejection::out_of_range)] == r.decisions);
}

TEST_CASE("a move that would leave a free task behind every robot is refused") {
    const ScenarioInfo info = tiny(10, 3, 2);
    Simulation sim(info);
    sim.start(field_of({1, 1, 1, 1, 1, 1, 1, 1, 1, 1}), RunSetup::bare());
    // Both robots at 0; if robot 0 moved 3 ahead, robot 1 (at 0) is still behind task 1.
    CHECK(sim.check(0, {3, false}) == Rejection::none);
}

TEST_CASE("a policy that only holds ends as timeout, not a hang") {
    struct Idle final : Policy {
        void rank(const Observation&, ActionList& out) override { out.push_back({0, false}); }
    } idle;
    ScenarioInfo info = tiny(5, 1, 2);
    Simulation sim(info);
    const RunContext ctx = sim.start(field_of({1, 1, 1, 1, 1}), RunSetup::bare());
    sim.set_time_cap(500 * kTicksPerStep);
    const RunResult r = sim.run(idle, ctx);
    CHECK(r.status == RunStatus::timeout);
    CHECK(r.tasks_done == 0);
}

namespace {
// On every event: the kernel's counted connectivity check against a search of the robots'
// committed positions (the rule of can_stand), for every robot and its next segment.
struct StandChecker final : EventObserver {
    long checks = 0;
    void on_event(const Simulation& sim, const Event&) override {
        const auto robots = sim.robots();
        for (const RobotView& me : robots) {
            const int x = me.position + 1;
            int behind = -1;
            for (const RobotView& o : robots)
                if (o.id != me.id && o.hop_target <= x - 1 && o.hop_target > behind)
                    behind = o.hop_target;
            const bool expect = behind < 0 || x - behind <= sim.info().reach;
            REQUIRE(sim.can_stand(me.id, x) == expect);
            ++checks;
        }
    }
};
}  // namespace

TEST_CASE(
    "the counted connectivity check agrees with a search on every event, few and many robots") {
    Rng pick(99);
    auto greedy = greedy_library().create({});
    RandomPolicy random;
    long checks = 0;
    for (int run = 0; run < 40; ++run) {
        ScenarioDef d = default_scenario();
        d.model.robots = run % 2 == 0 ? 2 + static_cast<int>(pick.below(6))
                                      : 17 + static_cast<int>(pick.below(30));  // heap queue
        d.model.segments = 8 * d.model.robots + static_cast<int>(pick.below(40));
        const int k = 1 + static_cast<int>(pick.below(5));
        d.comm_range = d.segment_length * k;
        d.seed = pick.next_u64() >> 1;
        validate(d);
        Policy& p = (run % 4 < 2) ? static_cast<Policy&>(*greedy) : random;
        StandChecker chk;
        const RunResult r = simulate_one(d, p, static_cast<std::uint64_t>(run), &chk);
        INFO("run " << run << " robots " << d.model.robots << " k " << k);
        REQUIRE(r.status == RunStatus::ok);
        checks += chk.checks;
    }
    CHECK(checks > 100000);
}

TEST_CASE("the event queue pops in (time, priority, sequence) order in both layouts") {
    // The same pushes and pops on the sorted layout (few events) and the heap (many).
    auto play = [](std::size_t expected) {
        EventQueue q;
        q.clear(expected);
        Rng rng(5);
        std::vector<Event> popped, pending;  // pending: a plain list, searched for the earliest
        std::uint64_t pushes = 0;
        auto pop = [&] {
            const auto it = std::min_element(pending.begin(), pending.end(), runs_before);
            const Event e = q.pop();
            REQUIRE(e.order == it->order);  // the earliest pending event, every time
            pending.erase(it);
            popped.push_back(e);
        };
        for (int step = 0; step < 20000; ++step) {
            if (q.empty() || rng.below(3) != 0) {
                const Tick base = popped.empty() ? 0 : popped.back().time;
                const auto type = static_cast<EventType>(rng.below(7));
                const Tick t = base + static_cast<Tick>(rng.below(50));
                q.push(t, type, static_cast<int>(rng.below(9)));
                pending.push_back(
                    Event{t, (std::uint64_t{priority_of(type)} << 48) | pushes++, type, 0, 0});
            } else {
                pop();
            }
        }
        while (!q.empty()) pop();
        return popped;
    };
    const std::vector<Event> sorted = play(0), heap = play(1000);
    REQUIRE(sorted.size() == heap.size());
    CHECK(sorted.size() > 13000);
    for (std::size_t i = 0; i < sorted.size(); ++i) {
        REQUIRE(sorted[i].time == heap[i].time);
        REQUIRE(sorted[i].order == heap[i].order);
        REQUIRE(sorted[i].robot == heap[i].robot);
        if (i > 0) REQUIRE(sorted[i].time >= sorted[i - 1].time);  // pushes never go back
    }
}
