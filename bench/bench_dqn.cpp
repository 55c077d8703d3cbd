// bench_dqn — the DQN network beside PyTorch (bench/torch_dqn.py): one forward pass for
// one state, one batch-64 Double-DQN update, and a whole training (paper preset).
#include <benchmark/benchmark.h>

#include "core/config/scenario.hpp"
#include "core/runtime/experience.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "nn/mlp.hpp"
#include "seqalloc/trainer.hpp"

using namespace seqalloc;
using namespace seqalloc::dqn;

namespace {
const std::vector<int> kSizes{16, 128, 64, 32, 32, 10};  // k = 4: 3k+4 inputs, 2(k+1) outputs

void BM_Forward1(benchmark::State& state) {
    Rng rng(1);
    Mlp net(kSizes);
    net.init(rng);
    Vec x(16);
    for (int i = 0; i < 16; ++i) x(i) = static_cast<float>(rng.normal());
    for (auto _ : state) {
        const Vec& q = net.forward1(x);
        benchmark::DoNotOptimize(q.data());
        x(0) += 1e-6f;
    }
}
BENCHMARK(BM_Forward1);

void BM_Update64(benchmark::State& state) {
    Rng rng(2);
    Mlp net(kSizes);
    net.init(rng);
    DoubleDqn learner(net, AdamConfig{}, 10);
    Batch b;
    b.s = Mat::Random(16, 64);
    b.s2 = Mat::Random(16, 64);
    for (int j = 0; j < 64; ++j) {
        b.a.push_back(static_cast<int>(rng.below(10)));
        b.r.push_back(static_cast<float>(rng.uniform()));
        b.disc.push_back(0.25f);
    }
    for (auto _ : state) benchmark::DoNotOptimize(learner.update(b));
}
BENCHMARK(BM_Update64);

// The paper preset: 10,000 greedy tuples collected, 20,000 updates, model written.
void BM_TrainPaper(benchmark::State& state) {
    static const PolicyLibrary lib =
        PolicyLibrary::open(SEQALLOC_BENCH_PLUGIN_DIR "/seqalloc_dqn.so");
    for (auto _ : state) {
        LocalTrainerHost host(default_scenario(), SEQALLOC_BENCH_PLUGIN_DIR "/seqalloc_greedy.so");
        PolicyConfig cfg;
        cfg.values = {{"preset", "paper"}};
        char err[256] = {0};
        if (lib.plugin().trainer->train(&host, &cfg, "/tmp/bench_dqn.model", err, sizeof err) != 0)
            state.SkipWithError(err);
    }
}
BENCHMARK(BM_TrainPaper)->Iterations(1)->Unit(benchmark::kSecond);
}  // namespace

BENCHMARK_MAIN();
