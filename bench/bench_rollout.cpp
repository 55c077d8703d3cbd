// bench_rollout — cost of the rollout policy (plugins/rollout, docs/rollout.md).
//
// * BM_Sandbox / BM_Clone: building a lookahead sandbox from an Observation, and cloning it.
// * BM_RolloutRun/<n_r>/<k>: one whole case-1 run with the rollout; counters give the time per
//   decision (us/decision) and per decision round. §V predicts O(n_r^2 n_n k) per round:
//   n_r deciders, each simulating `candidates` futures of m = k steps in which n_r robots act.
// * BM_RolloutRunDqn/<n_r>: the same with the DQN base (k = 4: the model's k), when
//   SEQALLOC_BENCH_DQN_MODEL names a model file.
// * BM_Partitioned/n_r/p0:P/local:L/dqn:D: one run of the partitioned rollout (partition=groups,
//   p0 = P / 100, sandbox=local when L) on a pipeline of 60 segments a robot, 5 to 200 robots
//   (docs/rollout.md, "The partitioned rollout"); D = 1 needs SEQALLOC_BENCH_DQN_MODEL.
// * BM_Setting/dqn:D/h32s4:H/batch:B: the settings of docs/rollout.md's performance table, with
//   the base's rankings, the DQN's forward passes and the sandboxes per decision (batch:1: the
//   rollout's batch=1, trials side by side).
#include <benchmark/benchmark.h>

#include <dlfcn.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <seqalloc/host.hpp>
#include <string>

#include "core/config/scenario.hpp"
#include "core/kernel/simulation.hpp"
#include "core/kernel/task_field.hpp"
#include "core/runtime/host_impl.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "core/runtime/run_setup.hpp"

using namespace seqalloc;

namespace {

// The plugin folder: the build's, or $SEQALLOC_BENCH_PLUGINS (another build's plugins, e.g. the
// previous release's, run on this kernel: a before/after comparison in one binary).
std::string plugin_dir() {
    const char* dir = std::getenv("SEQALLOC_BENCH_PLUGINS");
    return dir ? dir : SEQALLOC_BENCH_PLUGIN_DIR;
}

PolicyLibrary& greedy() {
    static PolicyLibrary lib = PolicyLibrary::open(plugin_dir() + "/seqalloc_greedy.so");
    return lib;
}
PolicyLibrary& rollout() {
    static PolicyLibrary lib = [] {
        setenv("SEQALLOC_PLUGIN_PATH", plugin_dir().c_str(),
               0);  // the rollout finds its base by name
        return PolicyLibrary::open(plugin_dir() + "/seqalloc_rollout.so");
    }();
    return lib;
}

ScenarioDef scenario(int robots, int k) {
    ScenarioDef d = default_scenario();
    d.model.robots = robots;
    d.comm_range = d.segment_length * k;
    return d;
}

// A case-1 simulation advanced with greedy to mid-run, and its Observation.
struct MidRun {
    explicit MidRun(const ScenarioDef& d) : sim(d.info()) {
        TaskField f;
        f.generate(sim.info(), d.seed, 0);
        sim.start(f, run_setup(d, 0));
        auto g = greedy().create({});
        sim.advance(*g, 400 * kTicksPerStep);
        obs.scenario = &sim.info();
        obs.now = sim.now();
        obs.robots = sim.robots();
        obs.tasks = sim.tasks();
    }
    Simulation sim;
    Observation obs;
};

void BM_Sandbox(benchmark::State& state) {
    MidRun m(scenario(static_cast<int>(state.range(0)), 4));
    const KernelHost host;
    Rng rng(1);
    for (auto _ : state) {
        auto box = host.make_sandbox(m.obs, rng);
        benchmark::DoNotOptimize(box.get());
    }
}
BENCHMARK(BM_Sandbox)->Arg(5)->Arg(9)->Unit(benchmark::kMicrosecond);

void BM_Clone(benchmark::State& state) {
    MidRun m(scenario(static_cast<int>(state.range(0)), 4));
    const KernelHost host;
    Rng rng(1);
    auto box = host.make_sandbox(m.obs, rng);
    for (auto _ : state) {
        auto copy = box->clone();
        benchmark::DoNotOptimize(copy.get());
    }
}
BENCHMARK(BM_Clone)->Arg(5)->Arg(9)->Unit(benchmark::kMicrosecond);

// Advancing a clone m steps with greedy: the unit of work of a candidate's evaluation.
void BM_CloneAdvance(benchmark::State& state) {
    MidRun m(scenario(5, 4));
    const KernelHost host;
    Rng rng(1);
    auto box = host.make_sandbox(m.obs, rng);
    auto g = greedy().create({});
    const double steps = static_cast<double>(state.range(0));
    for (auto _ : state) {
        auto copy = box->clone();
        benchmark::DoNotOptimize(copy->advance(*g, steps));
    }
}
BENCHMARK(BM_CloneAdvance)->Arg(4)->Arg(16)->Arg(1000000)->Unit(benchmark::kMicrosecond);

void run_rollout(benchmark::State& state, const ScenarioDef& def, const PolicyConfig& cfg) {
    auto policy = rollout().create(cfg);
    const KernelHost host;
    const ScenarioInfo info = def.info();
    Simulation sim(info);
    TaskField field;
    std::uint64_t run = 0, decisions = 0, rounds = 0;
    double completion = 0, cpu_us = 0;
    for (auto _ : state) {
        field.generate(info, def.seed, run);
        const RunContext ctx = sim.start(field, run_setup(def, run++, {.host = &host}));
        const std::clock_t c0 = std::clock();
        const RunResult r = sim.run(*policy, ctx);
        cpu_us += 1e6 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        decisions += r.decisions;
        rounds += r.rounds;
        completion += r.completion_steps;
    }
    const auto n = static_cast<double>(state.iterations());
    // CPU time of this thread (the machine is shared): microseconds per decision and per round.
    state.counters["cpu_us/decision"] = cpu_us / static_cast<double>(decisions);
    state.counters["cpu_us/round"] = cpu_us / static_cast<double>(rounds);
    state.counters["decisions/run"] = static_cast<double>(decisions) / n;
    state.counters["decisions/round"] =
        static_cast<double>(decisions) / static_cast<double>(rounds);
    state.counters["completion"] = completion / n;
}

void BM_RolloutRun(benchmark::State& state) {
    run_rollout(state, scenario(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))),
                PolicyConfig{});
}
BENCHMARK(BM_RolloutRun)
    ->ArgsProduct({{2, 3, 5, 7, 9, 12, 15}, {4}})
    ->ArgsProduct({{5}, {2, 3, 6, 8, 12}})
    ->ArgNames({"n_r", "k"})
    ->Unit(benchmark::kMillisecond);

void BM_RolloutRunDqn(benchmark::State& state) {
    const char* model = std::getenv("SEQALLOC_BENCH_DQN_MODEL");
    if (!model) {
        state.SkipWithError("set SEQALLOC_BENCH_DQN_MODEL=FILE (a k = 4 DQN model)");
        for (auto _ : state) {
        }
        return;
    }
    PolicyConfig cfg;
    cfg.values = {{"base", "dqn"}, {"model", model}};
    run_rollout(state, scenario(static_cast<int>(state.range(0)), 4), cfg);
}
void BM_Partitioned(benchmark::State& state) {
    const int robots = static_cast<int>(state.range(0));
    PolicyConfig cfg;
    cfg.values = {{"partition", "groups"},
                  {"p0", std::to_string(static_cast<double>(state.range(1)) / 100.0)},
                  {"sandbox", state.range(2) ? "local" : "full"}};
    if (state.range(3)) {
        const char* model = std::getenv("SEQALLOC_BENCH_DQN_MODEL");
        if (!model) {
            state.SkipWithError("set SEQALLOC_BENCH_DQN_MODEL=FILE (a k = 4 DQN model)");
            for (auto _ : state) {
            }
            return;
        }
        cfg.values["base"] = "dqn";
        cfg.values["model"] = model;
    }
    ScenarioDef def = scenario(robots, 4);
    def.model.segments = 60 * robots;
    run_rollout(state, def, cfg);
}
BENCHMARK(BM_Partitioned)
    ->Apply([](benchmark::internal::Benchmark* b) {
        for (int dqn : {0, 1})
            for (int n : {5, 10, 20, 50, 100, 200})
                for (int p0 : {0, 50, 100})
                    for (int local : {1, 0})
                        if (local || n <= 50) b->Args({n, p0, local, dqn});
    })
    ->ArgNames({"n_r", "p0", "local", "dqn"})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_RolloutRunDqn)
    ->Arg(2)
    ->Arg(5)
    ->Arg(9)
    ->Arg(15)
    ->ArgNames({"n_r"})
    ->Unit(benchmark::kMillisecond);

// The four settings on case 1 (5 robots, k = 4), one thread unless SEQALLOC_BENCH_THREADS:
// greedy or DQN base, paper defaults or horizon = 32 with 4 samples. Counters per decision:
// base rankings (states the base was asked about: one forward pass each before the DQN's
// cache), forward passes (the DQN's network evaluations), sandboxes built (sampled worlds
// plus the trials cloned from them), and the CPU time per decision and per run.
class CountingHost final : public Host {
public:
    explicit CountingHost(int threads) : inner_(threads) {}
    std::unique_ptr<Sandbox> make_sandbox(const Observation& obs, Rng& rng) const override {
        ++worlds;
        return inner_.make_sandbox(obs, rng);
    }
    PolicyPtr create_policy(const std::string& spec, const PolicyConfig& config) const override {
        return inner_.create_policy(spec, config);
    }
    void advance_all(std::span<Sandbox* const> boxes, Policy& base, double steps,
                     std::span<double> rewards) const override {
        trials += boxes.size();
        Counted counted(base, rankings);
        inner_.advance_all(boxes, counted, steps, rewards);
    }
    int threads() const override { return inner_.threads(); }
    mutable std::atomic<std::uint64_t> worlds{0}, trials{0}, rankings{0};

private:
    // Counts the states the base ranks, batched or one by one.
    class Counted final : public Policy {
    public:
        Counted(Policy& p, std::atomic<std::uint64_t>& n) : p_(p), n_(n) {}
        void rank(const Observation& obs, ActionList& out) override {
            ++n_;
            p_.rank(obs, out);
        }
        bool rank_batch(std::span<const Observation* const> obs,
                        std::span<ActionList> out) override {
            const bool ok = p_.rank_batch(obs, out);
            if (ok) n_ += obs.size();
            return ok;
        }

    private:
        Policy& p_;
        std::atomic<std::uint64_t>& n_;
    };
    KernelHost inner_;
};

std::uint64_t dqn_forward_passes() {
    // 0 for a DQN plugin without the counter (older ones: one forward pass per ranking).
    void* h = dlopen((plugin_dir() + "/seqalloc_dqn.so").c_str(), RTLD_NOW | RTLD_NOLOAD);
    if (!h) return 0;
    auto f = reinterpret_cast<std::uint64_t (*)()>(dlsym(h, "seqalloc_dqn_forward_passes"));
    const std::uint64_t n = f ? f() : 0;
    dlclose(h);
    return n;
}

void BM_Setting(benchmark::State& state) {
    const bool dqn = state.range(0) == 1, deep = state.range(1) == 1;
    const char* model = std::getenv("SEQALLOC_BENCH_DQN_MODEL");
    if (dqn && !model) {
        state.SkipWithError("set SEQALLOC_BENCH_DQN_MODEL=FILE (a k = 4 DQN model)");
        for (auto _ : state) {
        }
        return;
    }
    PolicyConfig cfg;
    if (dqn) cfg.values = {{"base", "dqn"}, {"model", model}};
    if (deep) cfg.values.insert({{"horizon", "32"}, {"samples", "4"}});
    if (state.range(2) == 1) cfg.values.insert({{"batch", "1"}});  // trials side by side
    const char* threads = std::getenv("SEQALLOC_BENCH_THREADS");
    const CountingHost host(threads ? std::atoi(threads) : 1);
    auto policy = rollout().create(cfg);
    const ScenarioDef def = scenario(5, 4);
    const ScenarioInfo info = def.info();
    Simulation sim(info);
    TaskField field;
    std::uint64_t run = 0, decisions = 0;
    double cpu_us = 0, wall_us = 0;
    const std::uint64_t fwd0 = dqn_forward_passes();
    for (auto _ : state) {
        field.generate(info, def.seed, run);
        const RunContext ctx = sim.start(field, run_setup(def, run++, {.host = &host}));
        const std::clock_t c0 = std::clock();
        const auto w0 = std::chrono::steady_clock::now();
        decisions += sim.run(*policy, ctx).decisions;
        wall_us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - w0)
                       .count();
        cpu_us += 1e6 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    }
    const auto d = static_cast<double>(decisions);
    state.counters["us/decision"] = cpu_us / d;
    state.counters["rankings/decision"] = static_cast<double>(host.rankings) / d;
    state.counters["forward/decision"] = static_cast<double>(dqn_forward_passes() - fwd0) / d;
    state.counters["sandboxes/decision"] = static_cast<double>(host.worlds + host.trials) / d;
    state.counters["cpu_ms/run"] = cpu_us / 1e3 / static_cast<double>(state.iterations());
    state.counters["wall_ms/run"] = wall_us / 1e3 / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Setting)
    ->ArgsProduct({{0, 1}, {0, 1}, {0}})
    ->Args({0, 1, 1})
    ->Args({1, 1, 1})
    ->ArgNames({"dqn", "h32s4", "batch"})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
