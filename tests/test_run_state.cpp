// The state of a run in named parts (core/kernel/run_state.hpp): each part clears itself, so
// a Simulation reused after any other run (mid-run, with failures, protocol rounds, pauses)
// starts or restores exactly as a fresh one; a copy goes on as the original; and the parts
// themselves derive and key what they should.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/config/scenario_io.hpp"
#include "core/kernel/decision_rounds.hpp"
#include "core/kernel/run_state.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

// Every figure of a run, so two runs compare field by field.
std::vector<double> figures(const RunResult& r) {
    std::vector<double> f = {static_cast<double>(r.status),
                             r.completion_steps,
                             r.wait_steps,
                             r.hold_steps,
                             static_cast<double>(r.events),
                             static_cast<double>(r.decisions),
                             static_cast<double>(r.rounds),
                             static_cast<double>(r.invalid_actions),
                             static_cast<double>(r.trace_hash & 0xffffffffu),
                             static_cast<double>(r.trace_hash >> 32),
                             static_cast<double>(r.tasks_done),
                             static_cast<double>(r.total_load)};
    for (auto n : r.rejections) f.push_back(static_cast<double>(n));
    const CommStats& c = r.comm;
    for (double v :
         {static_cast<double>(c.rounds), static_cast<double>(c.messages),
          static_cast<double>(c.messages_delivered), static_cast<double>(c.messages_lost),
          static_cast<double>(c.transmissions), static_cast<double>(c.collisions),
          static_cast<double>(c.bytes), c.latency_mean_steps, c.latency_p95_steps,
          c.protocol_wait_steps, static_cast<double>(c.stale_decisions),
          static_cast<double>(c.estimated_actions)})
        f.push_back(v);
    const FailureStats& x = r.failure;
    for (double v :
         {static_cast<double>(x.failures), static_cast<double>(x.repairs),
          static_cast<double>(x.tasks_lost), static_cast<double>(x.tasks_released),
          x.work_lost_steps, static_cast<double>(x.splits), x.split_steps, x.split_max_steps})
        f.push_back(v);
    return f;
}

// After every event: the future key (the robots', tasks' and schedule's share), the progress
// (the counters), the figures so far and the time cap.
class Recorder final : public EventObserver {
public:
    void on_event(const Simulation& sim, const Event&) override {
        std::vector<std::int64_t> key;
        sim.future_key(key);
        key.push_back(sim.now());
        key.push_back(sim.time_cap());
        key.push_back(static_cast<std::int64_t>(sim.progress_at(sim.now()) * 1024));
        key.push_back(static_cast<std::int64_t>(sim.result().trace_hash));
        key.push_back(static_cast<std::int64_t>(sim.result().hold_steps * 1024));
        for (std::size_t r = 0; r < sim.robots().size(); ++r)
            key.push_back(sim.resume_pending(static_cast<int>(r)));
        keys.push_back(std::move(key));
    }
    std::vector<std::vector<std::int64_t>> keys;
};

struct Kind {
    const char* comm;
    const char* failures;  // scripted
    double mtbf;           // steps, 0: none
    double repair;
    const char* work;
};

// Small and crowded (robots pause), with scripted failures and a split of the chain.
ScenarioDef scenario(const Kind& k) {
    ScenarioDef d = default_scenario();
    d.model.robots = 6;
    d.model.segments = 60;
    d.comm_range = d.segment_length * 3;
    set_scenario_key(d, "comm", k.comm);
    if (std::string(k.comm) != "ideal") set_scenario_key(d, "loss_rate", "0.2");
    set_scenario_key(d, "failures", k.failures);
    set_scenario_key(d, "mtbf", std::to_string(k.mtbf));
    set_scenario_key(d, "repair", std::to_string(k.repair));
    set_scenario_key(d, "failure_work", k.work);
    validate(d);
    return d;
}

const Kind kKinds[] = {
    {"ideal", "none", 0, 0, "lost"},
    {"chain", "none", 0, 0, "lost"},
    {"ideal", "3:2, 9:4", 40, 6, "kept"},
    {"aloha", "5:1", 30, 0, "lost"},
};

struct Started {
    TaskField field;
    RunContext ctx;
};

// Run `run` of `d` on `sim` (start() only).
Started start(Simulation& sim, const ScenarioDef& d, std::uint64_t run, const Host& host) {
    Started s;
    s.field.generate(d.info(), d.seed, run);
    s.ctx = sim.start(s.field, run_setup(d, run, {.host = &host}));
    return s;
}

// A Simulation left in the middle of run 7 of `dirty` (pauses, pending events, failures, the
// protocol's rounds: whatever that kind has at step 25).
void leave_mid_run(Simulation& sim, const ScenarioDef& dirty, const Host& host) {
    const Started s = start(sim, dirty, 7, host);
    RandomPolicy p;
    p.begin_run(s.ctx);
    REQUIRE(sim.advance(p, 25 * kTicksPerStep));
}

}  // namespace

TEST_CASE("a Simulation reused after any other run, left mid-run, starts as a fresh one") {
    const KernelHost host;
    for (const Kind& target : kKinds) {
        const ScenarioDef d = scenario(target);
        Simulation fresh(d.info());
        Recorder want;
        RandomPolicy p;
        const Started s = start(fresh, d, 3, host);
        const RunResult a = fresh.run(p, s.ctx, &want);
        REQUIRE(a.events > 50);
        for (const Kind& before : kKinds) {
            const ScenarioDef dirty = scenario(before);
            INFO("run " << target.comm << " " << target.failures << " after " << before.comm << " "
                        << before.failures);
            Simulation reused(d.info());
            leave_mid_run(reused, dirty, host);
            Recorder got;
            RandomPolicy q;
            const Started t = start(reused, d, 3, host);
            const RunResult b = reused.run(q, t.ctx, &got);
            CHECK(figures(b) == figures(a));
            CHECK(got.keys == want.keys);
        }
    }
}

TEST_CASE("restore() into a used Simulation gives the state and run a fresh one gets") {
    const KernelHost host;
    const Kind kinds[] = {kKinds[0], kKinds[2]};  // restored state without and with failures
    for (const Kind& source : kinds) {
        const ScenarioDef d = scenario(source);
        Simulation live(d.info());
        const Started s = start(live, d, 5, host);
        RandomPolicy p;
        p.begin_run(s.ctx);
        REQUIRE(live.advance(p, 30 * kTicksPerStep));
        const Observation obs = observe(live);
        Simulation fresh(d.info());
        fresh.restore(obs, s.field, ideal_rounds());
        std::vector<std::int64_t> want_key;
        fresh.future_key(want_key);
        Recorder want;
        RandomPolicy q;
        const RunResult a = fresh.run(q, run_context(fresh, d.seed, 5, &host), &want);
        for (const Kind& before : kKinds) {
            INFO("restore after " << before.comm << " " << before.failures);
            Simulation reused(d.info());
            leave_mid_run(reused, scenario(before), host);
            reused.restore(obs, s.field, ideal_rounds());
            std::vector<std::int64_t> key;
            reused.future_key(key);
            CHECK(key == want_key);
            Recorder got;
            RandomPolicy r;
            const RunResult b = reused.run(r, run_context(reused, d.seed, 5, &host), &got);
            CHECK(figures(b) == figures(a));
            CHECK(got.keys == want.keys);
        }
    }
}

TEST_CASE("a Simulation copied mid-run goes on exactly as the original") {
    const KernelHost host;
    for (const Kind& k : kKinds) {
        INFO(k.comm << " " << k.failures);
        const ScenarioDef d = scenario(k);
        Simulation sim(d.info());
        const Started s = start(sim, d, 4, host);
        RandomPolicy p;
        p.begin_run(s.ctx);
        REQUIRE(sim.advance(p, 20 * kTicksPerStep));
        Simulation copy = sim;
        RandomPolicy q = p;
        Recorder a, b;
        sim.advance(p, std::numeric_limits<Tick>::max(), &a);
        copy.advance(q, std::numeric_limits<Tick>::max(), &b);
        CHECK(figures(copy.result()) == figures(sim.result()));
        CHECK(b.keys == a.keys);
        CHECK(a.keys.size() > 20);
    }
}

TEST_CASE("the parts: robots derive their counts, tasks their lowest free one") {
    RobotsState robots;
    robots.start(4);
    robots.views[0].hop_target = robots.views[0].action_target = 3;
    robots.views[1].hop_target = 1, robots.views[1].action_target = 5;
    robots.views[2].activity = Activity::failed;
    robots.views[2].hop_target = robots.views[2].action_target = 2;
    robots.views[3].hop_target = robots.views[3].action_target = 9;  // beyond the last segment
    robots.finished = 3;
    robots.derive(6);
    CHECK(robots.alive == 3);
    CHECK(robots.finished == 0);
    CHECK(robots.committed == std::vector<int>{3, 1, 7, 9});  // failed: n_s + 1, nowhere
    CHECK(robots.committed_at.count(0) == 0);
    CHECK(robots.committed_at.count(1) == 1);
    CHECK(robots.committed_at.count(3) == 2);
    CHECK(robots.committed_at.count(6) == 2);
    CHECK(robots.target_at.count(3) == 1);
    CHECK(robots.target_at.count(5) == 2);
    robots.target_at.move(5, 2);
    CHECK(robots.target_at.count(2) == 1);
    robots.committed_at.step(1);
    CHECK(robots.committed_at.count(1) == 0);

    TasksState tasks;
    tasks.start(5);
    CHECK(tasks.views.size() == 6);
    CHECK(tasks.views[0].status == TaskStatus::done);
    tasks.views[1].status = TaskStatus::done;
    tasks.views[2].status = TaskStatus::assigned;
    tasks.views[2].holder = 1;
    tasks.lowest_free = 0;
    TaskField f;
    f.load = {0, 1, 2, 3, 4, 5};
    f.leak = {0, 0, 0, 0, 0, 0};
    tasks.set_field(f, 5);
    CHECK(tasks.lowest_free == 3);
    for (auto& t : tasks.views) t.status = TaskStatus::done;
    tasks.skip_to_free(5);
    CHECK(tasks.lowest_free == 6);  // none: n_s + 1
    std::vector<std::int64_t> key;
    tasks.views[2].status = TaskStatus::assigned;
    tasks.key(key);
    CHECK(key.size() == 6);
    CHECK(key[2] == static_cast<std::int64_t>(TaskStatus::assigned) * 65536 + 2);
}

TEST_CASE("the parts: counters, schedule and failures clear; the schedule keys its share") {
    TasksState tasks;
    tasks.start(5);
    tasks.field.load = {0, 1, 2, 3, 4, 5};
    for (auto& t : tasks.views) t.status = TaskStatus::done;
    tasks.views[2].status = TaskStatus::assigned;
    std::vector<std::int64_t> key;
    Counters c;
    c.result.events = 9;
    c.wait_ticks = c.hold_ticks = 5;
    c.ended = true;
    c.clear(ScenarioInfo{}, tasks, 100);
    CHECK(c.result.events == 0);
    CHECK(c.result.tasks_done == 4);  // segments 1 .. 5 done but the assigned one
    CHECK(c.result.total_load == 15);
    CHECK((c.wait_ticks == 0 && c.hold_ticks == 0 && !c.ended));
    CHECK(c.time_cap > 100);

    ScheduleState s;
    s.clear(3, 6, 50, 0);
    s.queue.push(60, EventType::hold_end, 1);
    s.queue.push(55, EventType::hop_arrive, 2);
    s.fresh_deciders = {0};
    s.round_at = 52;
    s.pause = true;
    key.clear();
    s.key(key);
    // resume flags, deciders (count, ids), round in 2, floor 0, two events earliest first
    const std::vector<std::int64_t> want = {0,  0,
                                            0,  1,
                                            0,  2,
                                            0,  2,
                                            5,  static_cast<std::int64_t>(EventType::hop_arrive),
                                            2,  0,
                                            10, static_cast<std::int64_t>(EventType::hold_end),
                                            1,  0};
    CHECK(key == want);
    s.clear(3, 6, 70, 0);
    CHECK((s.queue.empty() && s.fresh_deciders.empty() && s.round_at == -1 && !s.pause &&
           s.now == 70));

    FailureState x;
    x.live_since = {1, 2};
    x.kept_work = {3};
    x.split = true;
    x.plan.mtbf_ticks = 5;
    CHECK(x.on());
    x.clear();
    CHECK((!x.on() && x.kept_work.empty() && !x.split && !x.plan.on()));
}
