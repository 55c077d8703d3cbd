// bench_kernel — greedy runs per second on case 1, one thread, simulation alone.
// Target (issue 2): >= 50,000 runs/s (<= 20 us a run) on one core of the 2-core machine.
#include <benchmark/benchmark.h>

#include "core/plugin_loader.hpp"
#include "core/scenario.hpp"
#include "core/simulation.hpp"
#include "core/task_field.hpp"

using namespace seqalloc;

namespace {
PolicyLibrary& greedy() {
    static PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_BENCH_PLUGIN_DIR "/seqalloc_greedy.so");
    return lib;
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
    def.robots = static_cast<int>(state.range(0));
    const ScenarioInfo info = def.info();
    auto policy = greedy().create(PolicyConfig{});
    Simulation sim(info);
    TaskField field;
    std::uint64_t run = 0;
    std::uint64_t events = 0;
    for (auto _ : state) {
        field.generate(info, def.seed, run);
        sim.reset(field);
        RunContext ctx;
        ctx.scenario = &sim.info();
        ctx.run_number = run++;
        const RunResult r = sim.run(*policy, ctx);
        events += r.events;
        benchmark::DoNotOptimize(r.completion_steps);
    }
    state.counters["runs/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["events/run"] = static_cast<double>(events) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_GreedyRun)->Arg(5)->Arg(9)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
