// bench_comm — what the communication protocols cost: simulated round latency (ticks;
// 1000 ticks = one time step) of the chain protocol (Fig. 6 + Fig. 3) against n_r, and
// the wall-clock cost of computing one round's schedule. Also slotted ALOHA S against G.
//
//   build-comm/bench/bench_comm --benchmark_filter=Chain
//
// Counters: lat_mean, lat_p95 (simulated ticks over the benchmark's rounds), msgs and
// bytes per round; the time column is the wall cost per round. docs/protocols.md holds the
// table. Robots stand 3 segments apart with k = 4 (case 1: l_wc = 12 m, l_seg = 3 m), so
// consecutive robots are linked; every robot decides.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/base/streams.hpp"
#include "core/world/comm/aloha.hpp"
#include "core/world/comm/chain_protocol.hpp"

using namespace seqalloc;
using namespace seqalloc::comm;

namespace {

enum Variant : int { delay_only = 0, with_airtime = 1, with_loss = 2 };

CommConfig chain_config(int variant) {
    CommConfig cfg;
    cfg.mode = CommMode::chain;
    cfg.hop_delay = 0.01;  // 10 ticks mean per hop
    cfg.delay_dist = DelayDist::exponential;
    if (variant >= with_airtime) cfg.bitrate = 250'000;  // Zigbee, one step = 1 s
    if (variant >= with_loss) {
        cfg.loss_model = LossModel::gilbert;
        cfg.loss_rate = 0.1;
        cfg.burst_length = 4;
    }
    return cfg;
}

void report(benchmark::State& state, std::vector<double>& lat, double msgs, double bytes) {
    if (lat.empty()) return;
    std::sort(lat.begin(), lat.end());
    double sum = 0;
    for (double x : lat) sum += x;
    const auto n = static_cast<double>(lat.size());
    state.counters["lat_mean"] = sum / n;
    state.counters["lat_p95"] = lat[static_cast<std::size_t>(std::ceil(0.95 * n)) - 1];
    state.counters["msgs"] = msgs / n;
    state.counters["bytes"] = bytes / n;
}

}  // namespace

static void BM_ChainRound(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const CommConfig cfg = chain_config(static_cast<int>(state.range(1)));
    std::vector<int> pos(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) pos[static_cast<std::size_t>(i)] = 3 * i;
    const CommGraph graph(pos, 4);
    Channel ch(cfg, n, 1, static_cast<std::uint64_t>(n));
    std::vector<double> lat;
    double msgs = 0, bytes = 0;
    for (auto _ : state) {
        const ChainRound r = run_chain_round({pos, {}, 0, 0}, graph, ch);
        lat.push_back(static_cast<double>(r.latency()));
        msgs += static_cast<double>(r.counters.messages);
        bytes += static_cast<double>(r.counters.bytes);
        benchmark::DoNotOptimize(r.end);
    }
    report(state, lat, msgs, bytes);
}
BENCHMARK(BM_ChainRound)
    ->ArgsProduct({benchmark::CreateDenseRange(5, 50, 5), {delay_only, with_airtime, with_loss}})
    ->ArgNames({"n_r", "variant"});

// comm = aloha on the same line: beacon phase + local exchange + action passing.
static void BM_AlohaRound(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    CommConfig cfg = chain_config(delay_only);
    cfg.mode = CommMode::aloha;
    cfg.slot_time = 0.002;  // 2 ticks a slot
    std::vector<int> pos(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) pos[static_cast<std::size_t>(i)] = 3 * i;
    const CommGraph graph(pos, 4);
    Channel ch(cfg, n, 1, static_cast<std::uint64_t>(n));
    Rng access = stream(1, static_cast<std::uint64_t>(n), Purpose::medium_access);
    std::vector<double> lat;
    double msgs = 0, bytes = 0, slots = 0;
    for (auto _ : state) {
        const AlohaRound r = run_aloha_round({pos, {}, 0, 0}, graph, ch, access);
        lat.push_back(static_cast<double>(r.round.latency()));
        msgs += static_cast<double>(r.round.counters.messages);
        bytes += static_cast<double>(r.round.counters.bytes);
        slots += r.exchange.data_slots;
        benchmark::DoNotOptimize(r.round.end);
    }
    report(state, lat, msgs, bytes);
    state.counters["data_slots"] =
        slots / static_cast<double>(std::max<std::size_t>(lat.size(), 1));
}
BENCHMARK(BM_AlohaRound)->DenseRange(5, 50, 15)->ArgName("n_r");

// The same round partitioned as in Fig. 14 (ChainRequest::groups): every robot decides, each
// improving with probability p0 (P / 100) else opening a group, drawn anew each round (the
// kernel's rule, core/kernel/decision_rounds.cpp). Counters: the exchange's latency, the
// round's, the longest group (robots), all in the round's mean.
static void BM_PartitionedAlohaRound(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const double p0 = static_cast<double>(state.range(1)) / 100.0;
    CommConfig cfg = chain_config(delay_only);
    cfg.mode = CommMode::aloha;
    cfg.slot_time = 0.002;
    std::vector<int> pos(static_cast<std::size_t>(n)), groups(pos.size());
    for (int i = 0; i < n; ++i) pos[static_cast<std::size_t>(i)] = 3 * i;
    const CommGraph graph(pos, 4);
    Channel ch(cfg, n, 1, static_cast<std::uint64_t>(n));
    Rng access = stream(1, static_cast<std::uint64_t>(n), Purpose::medium_access);
    Rng draws = stream(1, static_cast<std::uint64_t>(n), Purpose::partition);
    std::vector<double> lat;
    double msgs = 0, bytes = 0, exchange = 0, longest = 0;
    AlohaRound r;
    for (auto _ : state) {
        int g = 0, run = 0, most = 0;
        for (int i = 0; i < n; ++i) {
            const bool maintain = !draws.bernoulli(p0);
            if (i > 0 && maintain) ++g;
            run = i > 0 && maintain ? 1 : run + 1;
            most = std::max(most, run);
            groups[static_cast<std::size_t>(i)] = g;
        }
        ChainRequest req{pos, {}, 0, 0};
        req.groups = groups;
        run_aloha_round(req, graph, ch, access, r);
        lat.push_back(static_cast<double>(r.round.latency()));
        exchange += static_cast<double>(r.exchange.latency());
        longest += most;
        msgs += static_cast<double>(r.round.counters.messages);
        bytes += static_cast<double>(r.round.counters.bytes);
        benchmark::DoNotOptimize(r.round.end);
    }
    report(state, lat, msgs, bytes);
    const auto rounds = static_cast<double>(std::max<std::size_t>(lat.size(), 1));
    state.counters["exchange"] = exchange / rounds;
    state.counters["longest_group"] = longest / rounds;
}
BENCHMARK(BM_PartitionedAlohaRound)
    ->ArgsProduct({{5, 10, 20, 50, 100, 200}, {0, 50, 75, 100}})
    ->ArgNames({"n_r", "p0"});

// Slotted ALOHA throughput at offered load G = range/10 (10^5 contenders).
static void BM_AlohaThroughput(benchmark::State& state) {
    const double G = static_cast<double>(state.range(0)) / 10.0;
    Rng rng = stream(7, static_cast<std::uint64_t>(state.range(0)), Purpose::medium_access);
    AlohaCounts total;
    for (auto _ : state) {
        const AlohaCounts c = aloha::simulate_load(G, 100'000, rng);
        total.slots += c.slots;
        total.success += c.success;
    }
    state.counters["G"] = G;
    state.counters["S"] = total.throughput();
    state.counters["theory"] = aloha::theory_throughput(G);
    state.counters["slots"] = static_cast<double>(total.slots);
}
BENCHMARK(BM_AlohaThroughput)
    ->Arg(1)
    ->Arg(2)
    ->Arg(5)
    ->Arg(8)
    ->Arg(10)
    ->Arg(12)
    ->Arg(15)
    ->Arg(20)
    ->Arg(30)
    ->ArgName("G10")
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
