// bench_kernel — greedy runs per second on case 1, one thread, simulation alone.
// Target: >= 50,000 runs/s (<= 20 us a run) on one core of the 2-core machine.
// BM_GreedyScaling: the cost per event against the robot count (README, "Speed").
#include <benchmark/benchmark.h>

#include "core/config/scenario.hpp"
#include "core/kernel/event_queue.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/kernel/simulation.hpp"
#include "core/kernel/task_field.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "core/runtime/run_setup.hpp"
#include "core/runtime/stepper.hpp"

using namespace seqalloc;

namespace {
PolicyLibrary& greedy() {
    static PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_BENCH_PLUGIN_DIR "/seqalloc_greedy.so");
    return lib;
}

// Greedy runs of `def`, one an iteration of `state` (run numbers 0, 1, ...): the events.
std::uint64_t greedy_runs(benchmark::State& state, const ScenarioDef& def) {
    const ScenarioInfo info = def.info();
    auto policy = greedy().create(PolicyConfig{});
    Simulation sim(info);
    TaskField field;
    std::uint64_t run = 0;
    std::uint64_t events = 0;
    for (auto _ : state) {
        field.generate(info, def.seed, run);
        const RunContext ctx = sim.start(field, run_setup(def, run++));
        const RunResult r = sim.run(*policy, ctx);
        events += r.events;
        benchmark::DoNotOptimize(r.completion_steps);
    }
    return events;
}
}  // namespace

static void BM_TaskField(benchmark::State& state) {
    const ScenarioInfo info = default_scenario().info();
    TaskField f;
    std::uint64_t run = 0;
    for (auto _ : state) {
        f.generate(info, 1, run++);
        benchmark::DoNotOptimize(f.load.data());
    }
}
BENCHMARK(BM_TaskField);

static void BM_GreedyRun(benchmark::State& state) {
    ScenarioDef def = default_scenario();
    def.model.robots = static_cast<int>(state.range(0));
    const std::uint64_t events = greedy_runs(state, def);
    state.counters["runs/s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["events/run"] =
        static_cast<double>(events) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_GreedyRun)->Arg(5)->Arg(9)->Unit(benchmark::kMicrosecond);

// The per-run proven bound (docs/model.md, "A bound for every run") of case 1's field: what
// every stored run pays on top of BM_GreedyRun.
static void BM_InstanceBound(benchmark::State& state) {
    ScenarioDef def = default_scenario();
    def.model.segments = static_cast<int>(state.range(0));
    const ScenarioInfo info = def.info();
    TaskField field;
    field.generate(info, def.seed, 0);
    for (auto _ : state) benchmark::DoNotOptimize(instance_bound(info, field.load).value);
}
BENCHMARK(BM_InstanceBound)->Arg(300)->Arg(100000)->Unit(benchmark::kMicrosecond);

// The same with robot failures on (docs/model.md): mtbf = 1000 steps, repair after 50, so a
// run of case 1 sees about four failures, as many repairs, and splits to close.
static void BM_GreedyRunFailures(benchmark::State& state) {
    ScenarioDef def = default_scenario();
    def.model.robots = static_cast<int>(state.range(0));
    def.failure.mtbf = 1000;
    def.failure.repair = 50;
    const ScenarioInfo info = def.info();
    auto policy = greedy().create(PolicyConfig{});
    Simulation sim(info);
    TaskField field;
    std::uint64_t run = 0;
    std::uint64_t events = 0, failures = 0;
    for (auto _ : state) {
        field.generate(info, def.seed, run);
        const RunContext ctx = sim.start(field, run_setup(def, run++));
        const RunResult r = sim.run(*policy, ctx);
        events += r.events;
        failures += r.failure.failures;
        benchmark::DoNotOptimize(r.completion_steps);
    }
    const auto n = static_cast<double>(state.iterations());
    state.counters["runs/s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
    state.counters["events/run"] = static_cast<double>(events) / n;
    state.counters["failures/run"] = static_cast<double>(failures) / n;
}
BENCHMARK(BM_GreedyRunFailures)->Arg(5)->Arg(9)->Unit(benchmark::kMicrosecond);

// The floor under a run: what any kernel of this model must do besides its own
// bookkeeping. A case-1 greedy run draws one task field, asks the policy ~500 times
// (one decision per action applied) and pops ~2,300 events (1,500 of them hops: 5
// robots x 300 segments). These three, measured alone, bound the kernel from below.

// One decision: the greedy plugin ranks its actions on the start state of case 1 (its
// cheapest path, every task free: a lower bound on a mid-run decision).
static void BM_GreedyDecision(benchmark::State& state) {
    const ScenarioDef def = default_scenario();
    const ScenarioInfo info = def.info();
    auto policy = greedy().create(PolicyConfig{});
    Simulation sim(info);
    TaskField field;
    field.generate(info, def.seed, 0);
    sim.start(field, run_setup(def, 0));
    Observation obs;
    obs.scenario = &sim.info();
    obs.robots = sim.robots();
    obs.tasks = sim.tasks();
    ActionList out;
    int self = 0;
    for (auto _ : state) {
        obs.self = self;
        self = self == info.robots - 1 ? 0 : self + 1;
        out.clear();
        policy->rank(obs, out);
        benchmark::DoNotOptimize(out.data());
    }
}
BENCHMARK(BM_GreedyDecision);

// One event through the future event list at a run's size (one pending event per robot
// plus a round): pop the earliest, push the robot's next one to 1-25 steps later.
static void BM_QueueEvent(benchmark::State& state) {
    EventQueue q;
    Rng rng(7);
    std::vector<Tick> delay(4096);  // drawn beforehand: the loop times the queue alone
    for (Tick& d : delay) d = static_cast<Tick>(1 + rng.below(25)) * kTicksPerStep;
    for (int r = 0; r < 6; ++r)
        q.push(delay[static_cast<std::size_t>(r)], EventType::hop_arrive, r);
    std::size_t i = 0;
    for (auto _ : state) {
        const Event e = q.pop();
        q.push(e.time + delay[i++ & 4095], e.type, e.robot);
        benchmark::DoNotOptimize(e.time);
    }
}
BENCHMARK(BM_QueueEvent);

// How a run's cost grows with the robot count: n_r robots on a pipeline of 60 segments per
// robot (the case-1 task model otherwise), greedy. The ns/event counter must stay flat or
// grow at most logarithmically in n_r: no per-event work may be linear in the robot count.
static void BM_GreedyScaling(benchmark::State& state) {
    ScenarioDef def = default_scenario();
    def.model.robots = static_cast<int>(state.range(0));
    def.model.segments = 60 * def.model.robots;
    const std::uint64_t events = greedy_runs(state, def);
    const auto runs = static_cast<double>(state.iterations());
    state.counters["events/run"] = static_cast<double>(events) / runs;
    // CPU time per event in ns (an inverted rate: Google Benchmark prints it with an "s").
    state.counters["ns/event"] =
        benchmark::Counter(static_cast<double>(events) * 1e-9,
                           benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_GreedyScaling)->Arg(5)->Arg(20)->Arg(100)->Arg(200)->Unit(benchmark::kMillisecond);

// A greedy run of case 1 driven from outside, one Stepper::step per decision (the Python
// environment's engine), beside BM_GreedyRun(5): the difference per decision is what stepping
// costs in C++ (mask and encoding not included).
static void BM_StepperGreedyRun(benchmark::State& state) {
    const ScenarioDef def = default_scenario();
    auto policy = greedy().create(PolicyConfig{});
    Stepper s(def);
    std::uint64_t run = 0, decisions = 0;
    ActionList out;
    for (auto _ : state) {
        s.reset(def.seed, run++);
        while (!s.ended()) {
            out.clear();
            policy->rank(s.observation(), out);
            s.step(out.empty() ? Action{0, false} : out.front());
        }
        decisions += s.result().decisions;
    }
    state.counters["decisions/s"] =
        benchmark::Counter(static_cast<double>(decisions), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepperGreedyRun)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
