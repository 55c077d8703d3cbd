// The exact optimum (core/optimum, docs/optimum.md): a hand-checked pipeline, the branch and
// bound against a plain exhaustive search, against greedy and random runs and the instance
// bound, replays through Simulation::run, a stopped search, and `seqalloc optimum`'s rows.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include "cli_helpers.hpp"
#include "core/config/scenario.hpp"
#include "core/kernel/decision_rounds.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/kernel/next_decision.hpp"
#include "core/optimum/optimum.hpp"
#include "core/optimum/scripted_policy.hpp"
#include "core/runtime/given_policy.hpp"
#include "seqalloc/random.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

ScenarioDef tiny_def(int segments, int reach, int robots) {
    ScenarioDef d = default_scenario();
    d.name = "tiny";
    d.model.segments = segments;
    d.model.robots = robots;
    d.model.move_steps = 1;
    d.segment_length = 1;
    d.comm_range = reach;
    return d;
}

TaskField field_of(const std::vector<int>& loads) {
    TaskField f;
    f.load.assign(1, 0);
    for (int l : loads) f.load.push_back(l);
    f.leak.assign(f.load.size(), 0);
    return f;
}

TaskField random_field(int segments, int max_load, Rng& rng) {
    std::vector<int> loads;
    for (int i = 0; i < segments; ++i)
        loads.push_back(1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(max_load))));
    return field_of(loads);
}

// Run 0 of `def` with seed 1 on `f`, stopped at its first decision (the optimum's root).
void start_stepping(Simulation& sim, const ScenarioDef& def, const TaskField& f) {
    sim.start(f, run_setup(def, 0, {.seed = 1}));
    NextDecision next(sim);
    next.begin();
    next.reach();
}

// The plain exhaustive search over the same action tree: every accepted action and the hold,
// no table and none of the search's estimate. Holds make the tree infinite, so it cuts where
// some robot cannot finish its current action and walk to n_s before the best so far (every
// schedule obeys that). Returns false when it needs more than `budget` nodes.
struct Brute {
    Tick best;
    long nodes = 0, budget;
    static Tick own_finish(const Simulation& s, const RobotView& rv) {
        const Tick hop = s.info().move_steps * kTicksPerStep;
        const auto load = [&s](int seg) { return s.field().load[seg] * kTicksPerStep; };
        Tick t = s.now() + (s.info().segments - rv.action_target) * hop;
        if (rv.activity == Activity::working)
            return t + rv.work_started + load(rv.task_segment) - s.now();
        if (rv.task_segment > 0) t += load(rv.task_segment);
        if (rv.activity == Activity::moving)
            t += rv.since + hop - s.now() + (rv.action_target - rv.hop_target) * hop;
        if (rv.activity == Activity::paused) t += (rv.action_target - rv.position) * hop;
        if (rv.activity == Activity::holding) t += rv.since + kTicksPerStep - s.now();
        return t;
    }
    bool go(const Simulation& s) {
        if (++nodes > budget) return false;
        const ScenarioInfo& info = s.info();
        for (const RobotView& rv : s.robots())
            if (own_finish(s, rv) >= best) return true;
        const int r = s.rounds().pending_robot();
        for (int i = 0; i < 2 * (info.reach + 1); ++i) {
            const Action a = Action::from_index(i);
            if (i != 0 && s.check(r, a) != Rejection::none) continue;
            Simulation c = s;
            GivenPolicy g(a);
            NextDecision next(c);
            next.decide(g);
            next.reach();
            if (c.ended()) {
                if (c.result().status == RunStatus::ok) best = std::min(best, c.now());
            } else if (!go(c)) {
                return false;
            }
        }
        return true;
    }
};

RunResult greedy_run(const ScenarioDef& def, const TaskField& f, Schedule* schedule = nullptr) {
    auto greedy = greedy_library().create({});
    RunResult r;
    Schedule s = record_schedule(def, f, def.seed, 0, *greedy, &r);
    if (schedule) *schedule = s;
    return r;
}

}  // namespace

TEST_CASE("optimum: the worked example of docs/model.md") {
    // Two robots, k = 1, loads 9, 1, 1 (greedy: 12). Whoever does task 1 (load 9) stands on
    // segment 1 from t >= 1 (the first hop) to t >= 10 and then walks two segments: 12 at the
    // earliest, so greedy's 12 is optimal; the root estimate (min c_r + m_1 = 3 + 9) proves it.
    const ScenarioDef def = tiny_def(3, 1, 2);
    const TaskField f = field_of({9, 1, 1});
    const OptimumResult r = solve_optimum(def, f, 1, 0);
    CHECK(r.proven);
    CHECK(r.completion == 12.0);
    CHECK(r.lower_bound == 12.0);
    CHECK(r.root_bound == 12.0);
    const RunResult replay = replay_schedule(def, f, 1, 0, r.schedule);
    CHECK(replay.status == RunStatus::ok);
    CHECK(replay.completion_steps == 12.0);
}

namespace {
// Is there a schedule completing before `c` steps? The exhaustive search says, within `budget`
// nodes (nullopt: it needs more).
std::optional<bool> anything_before(const ScenarioDef& def, const TaskField& f, double c,
                                    long budget) {
    Simulation sim(def.info());
    start_stepping(sim, def, f);
    const Tick limit = static_cast<Tick>(std::llround(c * kTicksPerStep));
    Brute b{limit, 0, budget};
    if (!b.go(sim)) return std::nullopt;
    return b.best < limit;
}
}  // namespace

TEST_CASE("optimum: a pipeline where the optimum beats greedy") {
    // k = 1, loads 1, 1, 2 on 2 robots. Greedy: robot 1 takes task 2 at t = 1 (done 3), so task 3
    // (load 2) starts at t = 4 and ends at 6. Better: robot 1 only walks to segment 2 (t = 2);
    // at t = 2 robot 0 (done with task 1) takes task 2 and robot 1 task 3 (robot 0 committed to
    // segment 2 first, so the hop to 3 keeps the chain): task 3 ends at 5, task 2 at 4 and
    // robot 0 reaches segment 3 at 5. The work bound (4 units on 2 robots + 3 segments) is 5.
    const ScenarioDef def = tiny_def(3, 1, 2);
    const TaskField f = field_of({1, 1, 2});
    const OptimumResult r = solve_optimum(def, f, 1, 0);
    REQUIRE(r.proven);
    CHECK(r.completion == 5.0);
    CHECK(greedy_run(def, f).completion_steps == 6.0);
    const Schedule expected = {{0, {1, true}}, {1, {1, false}}, {1, {1, false}},
                               {0, {1, true}}, {1, {1, true}},  {0, {1, false}}};
    CHECK(r.schedule == expected);
    CHECK(anything_before(def, f, r.completion, 5'000'000) == std::optional<bool>(false));
    CHECK(replay_schedule(def, f, 1, 0, r.schedule).completion_steps == 5.0);
}

TEST_CASE("optimum: branch and bound = exhaustive search on tiny instances") {
    // The search's optimum C is achieved (its schedule replays to C) and the exhaustive search
    // over the same tree finds nothing before C: C is the minimum.
    Rng rng(20261221);
    int checked = 0;
    for (int trial = 0; trial < 150; ++trial) {
        const int n = 2 + static_cast<int>(rng.below(4));       // n_s 2..5
        const int robots = 2 + static_cast<int>(rng.below(2));  // 2..3
        const int k = 1 + static_cast<int>(rng.below(2));       // 1..2
        const ScenarioDef def = tiny_def(n, k, robots);
        const TaskField f = random_field(n, 3, rng);
        INFO("trial " << trial << " n_s " << n << " robots " << robots << " k " << k);
        const OptimumResult r = solve_optimum(def, f, 1, 0);
        REQUIRE(r.proven);
        OptimumOptions no_table;
        no_table.use_table = false;
        CHECK(solve_optimum(def, f, 1, 0, no_table).completion == r.completion);
        const RunResult replay = replay_schedule(def, f, 1, 0, r.schedule);
        CHECK(replay.status == RunStatus::ok);
        CHECK(replay.completion_steps == r.completion);
        const std::optional<bool> better = anything_before(def, f, r.completion, 40'000);
        if (!better) continue;  // too big for the plain search
        ++checked;
        CHECK_FALSE(*better);
    }
    WARN("exhaustively checked " << checked << " of 150");
    CHECK(checked >= 60);
}

TEST_CASE("optimum: never above greedy or a random policy, never below the instance bound") {
    Rng rng(7);
    for (int trial = 0; trial < 100; ++trial) {
        const int n = 3 + static_cast<int>(rng.below(6));       // n_s 3..8
        const int robots = 2 + static_cast<int>(rng.below(2));  // 2..3
        const int k = 1 + static_cast<int>(rng.below(3));       // 1..3
        const ScenarioDef def = tiny_def(n, k, robots);
        const TaskField f = random_field(n, trial % 3 == 0 ? 12 : 4, rng);
        INFO("trial " << trial << " n_s " << n << " robots " << robots << " k " << k);
        Schedule greedy_schedule;
        const RunResult greedy = greedy_run(def, f, &greedy_schedule);
        OptimumOptions opt;
        opt.initial_schedule = greedy_schedule;
        opt.initial_completion = greedy.completion_steps;
        const OptimumResult r = solve_optimum(def, f, 1, trial, opt);
        REQUIRE(r.proven);
        CHECK(r.completion <= greedy.completion_steps);
        CHECK(r.completion >= instance_bound(def.info(), f.load).value - 1e-9);
        CHECK(r.instance_bound == instance_bound(def.info(), f.load).value);
        CHECK(r.lower_bound == r.completion);
        // Without greedy's schedule the search finds the same optimum.
        CHECK(solve_optimum(def, f, 1, trial).completion == r.completion);
        RandomPolicy random;
        RunResult rr;
        (void)record_schedule(def, f, 1, trial, random, &rr);
        if (rr.status == RunStatus::ok) CHECK(r.completion <= rr.completion_steps);
        const RunResult replay = replay_schedule(def, f, 1, trial, r.schedule);
        CHECK(replay.status == RunStatus::ok);
        CHECK(replay.completion_steps == r.completion);
    }
}

TEST_CASE("optimum: the scripted policy refuses another robot's decision") {
    const ScenarioDef def = tiny_def(3, 1, 2);
    const TaskField f = field_of({9, 1, 1});
    Schedule wrong = {{1, Action{1, true}}};  // robot 0 decides first
    CHECK_THROWS_WITH(replay_schedule(def, f, 1, 0, wrong), Catch::Contains("robot 0"));
}

TEST_CASE("optimum: a search stopped by its time limit reports a valid bound") {
    ScenarioDef def = tiny_def(24, 2, 3);
    def.model.mu_low = 2;
    def.model.mu_high = 25;
    def.model.high_every = 5;
    def.model.alpha = 0.2;
    TaskField f;
    f.generate(def.info(), 1, 0);
    OptimumOptions opt;
    opt.time_limit_s = 1e-9;  // stops at the first look at the clock after a schedule is found
    const OptimumResult r = solve_optimum(def, f, 1, 0, opt);
    REQUIRE_FALSE(r.proven);
    REQUIRE(std::isfinite(r.completion));
    CHECK(r.lower_bound <= r.completion);
    CHECK(r.lower_bound >= r.root_bound);
    const RunResult replay = replay_schedule(def, f, 1, 0, r.schedule);
    CHECK(replay.status == RunStatus::ok);
    CHECK(replay.completion_steps == r.completion);
    // The same search again: the same first schedule (deterministic up to the clock).
    CHECK(solve_optimum(def, f, 1, 0, opt).schedule == r.schedule);
}

TEST_CASE("optimum: a search stopped by its memory budget reports a valid bound") {
    ScenarioDef def = tiny_def(24, 2, 3);
    def.model.high_every = 5;
    def.model.mu_high = 25;
    TaskField f;
    f.generate(def.info(), 1, 0);
    auto greedy = greedy_library().create({});
    OptimumOptions opt;
    RunResult g;
    opt.initial_schedule = record_schedule(def, f, 1, 0, *greedy, &g);
    opt.initial_completion = g.completion_steps;
    opt.memory_bytes = 1;  // passed as soon as the first level holds a copy
    const OptimumResult r = solve_optimum(def, f, 1, 0, opt);
    REQUIRE_FALSE(r.proven);
    CHECK(r.memory_stop);
    CHECK(r.completion <= g.completion_steps);
    CHECK(r.lower_bound <= r.completion);
    CHECK(r.lower_bound >= r.root_bound);
    CHECK(replay_schedule(def, f, 1, 0, r.schedule).completion_steps == r.completion);
    // Without a first schedule the budget stops the first dive: no schedule, no crash.
    OptimumOptions bare;
    bare.memory_bytes = 1;
    const OptimumResult none = solve_optimum(def, f, 1, 0, bare);
    CHECK(none.memory_stop);
    CHECK_FALSE(none.proven);
}

TEST_CASE("optimum: refuses protocols and robot failures") {
    ScenarioDef def = tiny_def(3, 1, 2);
    def.failure.scripted = "1:0";
    CHECK_THROWS_AS(solve_optimum(def, field_of({1, 1, 1}), 1, 0), InputError);
}

TEST_CASE("seqalloc optimum stores the run with its bounds and scalars") {
    const auto dir = fresh_temp_dir("seqalloc-optimum-test");
    const auto db = dir / "o.db";
    const std::string cmd = seqalloc_exe() +
                            " optimum --segments 6 --robots 2 --comm_range 6 --segment_length 3"
                            " --runs 2 --time-limit 30 --db " +
                            db.string() + " >" + (dir / "out.txt").string() + " 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    CHECK(sql_scalar(db, "SELECT count(*) FROM run WHERE policy = 'optimum'") == 2);
    CHECK(sql_scalar(db, "SELECT count(*) FROM lower_bound WHERE name = 'optimum'") == 2);
    CHECK(sql_scalar(db, "SELECT count(*) FROM lower_bound WHERE name = 'instance'") == 2);
    CHECK(sql_scalar(db, "SELECT count(*) FROM scalar WHERE name = 'proven' AND value = 1") == 2);
    CHECK(sql_scalar(db, "SELECT count(*) FROM scalar WHERE name = 'search_nodes'") == 2);
    // The stored completion (the replay's) is the proven optimum.
    CHECK(sql_scalar(db,
                     "SELECT count(*) FROM run r JOIN lower_bound b ON b.run_id = r.run_id "
                     "WHERE b.name = 'optimum' AND b.value = r.completion_time") == 2);
    // Bad input: nothing written, exit 2.
    const auto bad = dir / "bad.db";
    CHECK(WEXITSTATUS(std::system(
              (seqalloc_exe() + " optimum --time-limit 0 --db " + bad.string() + " >/dev/null 2>&1")
                  .c_str())) == 2);
    CHECK(WEXITSTATUS(std::system(
              (seqalloc_exe() + " optimum --comm chain --db " + bad.string() + " >/dev/null 2>&1")
                  .c_str())) == 2);
    CHECK_FALSE(std::filesystem::exists(bad));
}

namespace {
// The attack cases' default size: a fifth under the sanitizers (they check memory there, not
// the bound; the Release suite runs the full default).
int attack_trials(int release) {
#if defined(__SANITIZE_ADDRESS__)
    return release / 5;
#else
    return release;
#endif
}

// Loads of many shapes for the attack below: small, wide, all equal, one or two huge tasks.
TaskField attack_field(int n, Rng& rng, int& shape) {
    shape = static_cast<int>(rng.below(6));
    std::vector<int> loads(static_cast<std::size_t>(n));
    const int equal = 1 + static_cast<int>(rng.below(20));
    for (int i = 0; i < n; ++i) {
        switch (shape) {
            case 0:
                loads[i] = 1 + static_cast<int>(rng.below(3));
                break;
            case 1:
                loads[i] = 1 + static_cast<int>(rng.below(12));
                break;
            case 2:
                loads[i] = equal;
                break;
            case 3:
            case 4:
                loads[i] = 1 + static_cast<int>(rng.below(2));
                break;
            default:
                loads[i] = 1 + static_cast<int>(rng.below(40));
                break;
        }
    }
    if (shape == 3 || shape == 4) {  // one (3) or two (4) huge tasks anywhere
        loads[rng.below(static_cast<std::uint64_t>(n))] = 30 + static_cast<int>(rng.below(170));
        if (shape == 4)
            loads[rng.below(static_cast<std::uint64_t>(n))] = 30 + static_cast<int>(rng.below(170));
    }
    return field_of(loads);
}
}  // namespace

TEST_CASE("optimum: attack on the instance bound and the search (random tiny pipelines)") {
    // The optimum found WITHOUT the instance bound in its estimate is never below the bound,
    // never above greedy, equals the search with the bound, and (n_s <= 4) equals the plain
    // exhaustive search. SEQALLOC_ATTACK_TRIALS sets the number of pipelines (default 20; the
    // review ran 3,300 with no failure, docs/optimum.md),
    // SEQALLOC_ATTACK_SEED the stream.
    const char* env = std::getenv("SEQALLOC_ATTACK_TRIALS");
    const int trials = env ? std::atoi(env) : attack_trials(20);
    const char* seed_env = std::getenv("SEQALLOC_ATTACK_SEED");
    Rng rng(seed_env ? std::strtoull(seed_env, nullptr, 10) : 977);
    int proven = 0, brute_checked = 0, tight = 0;
    for (int trial = 0; trial < trials; ++trial) {
        const int n = 2 + static_cast<int>(rng.below(9));       // n_s 2..10
        const int robots = 2 + static_cast<int>(rng.below(3));  // 2..4
        const int k = 1 + static_cast<int>(rng.below(3));       // 1..3
        ScenarioDef def = tiny_def(n, k, robots);
        def.model.move_steps = 1 + static_cast<int>(rng.below(3));  // 1..3
        int shape = 0;
        const TaskField f = attack_field(n, rng, shape);
        std::string loads;
        for (int i = 1; i <= n; ++i) loads += std::to_string(f.load[i]) + " ";
        INFO("trial " << trial << " n_s " << n << " robots " << robots << " k " << k << " n_l "
                      << def.model.move_steps << " loads " << loads);
        const InstanceBound ib = instance_bound(def.info(), f.load);
        Schedule gs;
        const RunResult greedy = greedy_run(def, f, &gs);
        REQUIRE(greedy.status == RunStatus::ok);
        CHECK(greedy.completion_steps >= ib.value - 1e-9);
        OptimumOptions opt;
        opt.initial_schedule = gs;
        opt.initial_completion = greedy.completion_steps;
        opt.time_limit_s = 0.2;
        opt.use_instance_bound = false;
        const OptimumResult r = solve_optimum(def, f, 1, 0, opt);
        CHECK(r.completion <= greedy.completion_steps);
        CHECK(r.lower_bound <= r.completion);
        if (!r.proven) continue;
        ++proven;
        CHECK(r.completion >= ib.value - 1e-9);
        tight += r.completion < ib.value + 1e-9;
        OptimumOptions with = opt;
        with.use_instance_bound = true;
        const OptimumResult r2 = solve_optimum(def, f, 1, 0, with);
        if (r2.proven) CHECK(r2.completion == r.completion);
        CHECK(replay_schedule(def, f, 1, 0, r.schedule).completion_steps == r.completion);
        if (n <= 4) {
            Simulation sim(def.info());
            start_stepping(sim, def, f);
            // Everything up to greedy's completion (one step more as the cut).
            Brute b{static_cast<Tick>(std::llround(greedy.completion_steps * kTicksPerStep)) +
                        kTicksPerStep,
                    0, 300'000};
            if (b.go(sim)) {
                ++brute_checked;
                CHECK(to_steps(b.best) == r.completion);
                CHECK(to_steps(b.best) >= ib.value - 1e-9);
            }
        }
    }
    WARN("attack: " << trials << " pipelines, " << proven << " proven, " << tight
                    << " at the bound, " << brute_checked << " checked exhaustively");
    // Most pipelines prove with the bound left out (a share, so only on a sample that can show
    // it: the sanitizer builds run a handful).
    if (trials >= 20) CHECK(proven * 10 >= trials * 8);
}

TEST_CASE("optimum: attack, the tiniest pipelines against the exhaustive search") {
    // n_s 2..4, 2-4 robots, k 1-3, n_l 1-3, loads up to 15 (all equal, one large, random):
    // the plain exhaustive search (no estimate, no table, no instance bound) finds exactly the
    // search's optimum, and nothing below the instance bound. SEQALLOC_ATTACK_TRIALS /
    // SEQALLOC_ATTACK_SEED as above (default 10).
    const char* env = std::getenv("SEQALLOC_ATTACK_TRIALS");
    const int trials = env ? std::atoi(env) : attack_trials(10);
    const char* seed_env = std::getenv("SEQALLOC_ATTACK_SEED");
    Rng rng(seed_env ? std::strtoull(seed_env, nullptr, 10) + 5 : 982);
    int checked = 0, tight = 0;
    for (int trial = 0; trial < trials; ++trial) {
        const int n = 2 + static_cast<int>(rng.below(3));
        const int robots = 2 + static_cast<int>(rng.below(3));
        const int k = 1 + static_cast<int>(rng.below(3));
        ScenarioDef def = tiny_def(n, k, robots);
        def.model.move_steps = 1 + static_cast<int>(rng.below(3));
        std::vector<int> loads(static_cast<std::size_t>(n));
        const int shape = static_cast<int>(rng.below(3));
        const int equal = 1 + static_cast<int>(rng.below(8));
        for (int& l : loads)
            l = shape == 0 ? equal : 1 + static_cast<int>(rng.below(shape == 1 ? 3 : 8));
        if (shape == 1) loads[rng.below(static_cast<std::uint64_t>(n))] = 8 + rng.below(8);
        const TaskField f = field_of(loads);
        std::string text;
        for (int l : loads) text += std::to_string(l) + " ";
        INFO("trial " << trial << " n_s " << n << " robots " << robots << " k " << k << " n_l "
                      << def.model.move_steps << " loads " << text);
        const double ib = instance_bound(def.info(), f.load).value;
        const RunResult greedy = greedy_run(def, f);
        Simulation sim(def.info());
        start_stepping(sim, def, f);
        // Anything before greedy's completion (none: greedy's is the optimum).
        Brute b{static_cast<Tick>(std::llround(greedy.completion_steps * kTicksPerStep)), 0,
                500'000};
        if (!b.go(sim)) continue;
        ++checked;
        const double brute = to_steps(b.best);
        CHECK(brute >= ib - 1e-9);
        tight += brute < ib + 1e-9;
        OptimumOptions opt;
        opt.use_instance_bound = false;
        const OptimumResult r = solve_optimum(def, f, 1, 0, opt);
        REQUIRE(r.proven);
        CHECK(r.completion == brute);
        CHECK(solve_optimum(def, f, 1, 0).completion == brute);
    }
    WARN("exhaustive attack: " << checked << " of " << trials << " checked, " << tight
                               << " at the bound");
    CHECK(checked * 5 >= trials);
}
