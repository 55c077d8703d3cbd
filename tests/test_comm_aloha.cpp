// tests/test_comm_aloha.cpp — slotted ALOHA against theory, beacon estimation, local exchange.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "core/base/streams.hpp"
#include "core/world/comm/aloha.hpp"

using namespace seqalloc;
using namespace seqalloc::comm;

TEST_CASE("ALOHA throughput matches S = G e^-G within 2% for G in [0.1, 3]", "[comm][aloha]") {
    // 10^6 slots: the standard error of S is below 0.4% of S over the whole range, so the
    // 2% band is more than 5 sigma wide at every G (and the seeds are fixed).
    constexpr std::uint64_t slots = 1'000'000;
    double best_g = 0, best_s = 0;
    for (int i = 1; i <= 30; ++i) {
        const double G = 0.1 * i;
        Rng rng = stream(2024, static_cast<std::uint64_t>(i), Purpose::medium_access);
        const AlohaCounts c = aloha::simulate_load(G, slots, rng);
        const double theory = aloha::theory_throughput(G);
        INFO("G = " << G << " S = " << c.throughput() << " theory = " << theory);
        CHECK(std::abs(c.throughput() - theory) / theory < 0.02);
        CHECK(c.idle + c.success + c.collision == slots);
        if (c.throughput() > best_s) best_s = c.throughput(), best_g = G;
    }
    CHECK(best_g >= 0.8);
    CHECK(best_g <= 1.2);
    CHECK(std::abs(best_s - std::exp(-1.0)) < 0.02 * std::exp(-1.0));
}

TEST_CASE("ALOHA slot outcome matches the finite-N formula", "[comm][aloha]") {
    for (auto [N, p] : {std::pair<int, double>{1, 0.3}, {3, 0.5}, {10, 0.1}, {50, 0.02}}) {
        Rng rng(77 + static_cast<std::uint64_t>(N));
        const AlohaCounts c = aloha::simulate(static_cast<std::uint64_t>(N), p, 400'000, rng);
        const double theory = aloha::finite_throughput(N, p);
        INFO("N = " << N << " p = " << p);
        CHECK(c.throughput() == Approx(theory).epsilon(0.02));
        CHECK(static_cast<double>(c.idle) / c.slots == Approx(std::pow(1 - p, N)).epsilon(0.02));
    }
    Rng rng(1);
    CHECK(aloha::slot(0, 0.5, rng) == SlotOutcome::idle);
    CHECK(aloha::slot(1, 1.0, rng) == SlotOutcome::success);
    CHECK(aloha::slot(2, 1.0, rng) == SlotOutcome::collision);
    CHECK(aloha::slot(5, 0.0, rng) == SlotOutcome::idle);
}

TEST_CASE("ALOHA simulate is slot() repeated on the same stream", "[comm][aloha]") {
    for (auto [N, p] : {std::pair<std::uint64_t, double>{0, 0.3},
                        {1, 0.3},
                        {7, 0.2},
                        {1000, 1e-3},
                        {3, 1.0},
                        {3, 0.0}}) {
        Rng a(31 + N), b(31 + N);
        const AlohaCounts c = aloha::simulate(N, p, 2000, a);
        AlohaCounts d;
        d.slots = 2000;
        for (int i = 0; i < 2000; ++i) {
            switch (aloha::slot(N, p, b)) {
                case SlotOutcome::idle:
                    ++d.idle;
                    break;
                case SlotOutcome::success:
                    ++d.success;
                    break;
                case SlotOutcome::collision:
                    ++d.collision;
                    break;
            }
        }
        INFO("N = " << N << " p = " << p);
        CHECK(c.idle == d.idle);
        CHECK(c.success == d.success);
        CHECK(c.collision == d.collision);
        CHECK(a.uniform() == b.uniform());  // same draws consumed
    }
}

TEST_CASE("Beacon estimate in one collision domain equals the exchange's beacon phase",
          "[comm][aloha]") {
    // A clique: every robot hears every other, so robot 0 of exchange() sees what the
    // estimator of estimate_contenders() sees, from the same draws.
    CommConfig cfg;
    for (int n : {1, 2, 5, 9}) {
        std::vector<int> pos(static_cast<std::size_t>(n), 0);
        CommGraph g(pos, 4);
        for (std::uint64_t t = 0; t < 20; ++t) {
            Rng a = stream(13, t, Purpose::medium_access), b = a;
            const BeaconEstimate e = aloha::estimate_contenders(n, cfg, a);
            const AlohaExchange x = aloha::exchange(g, cfg, b, nullptr, 0);
            INFO("n = " << n << " t = " << t);
            CHECK(e.slots == x.beacon_slots);
            CHECK(e.n_hat == x.n_hat[0]);
            CHECK(e.p == x.p[0]);
        }
    }
}

TEST_CASE("Beacon estimate picks p near 1/n for n contenders", "[comm][aloha]") {
    CommConfig cfg;  // 6 frames × 16 slots, q = 1/2 ... 1/64
    for (int n : {1, 2, 5, 10, 20, 40}) {
        Rng rng = stream(9, static_cast<std::uint64_t>(n), Purpose::medium_access);
        std::vector<double> est;
        double eff = 0;
        constexpr int trials = 300;
        for (int t = 0; t < trials; ++t) {
            const BeaconEstimate e = aloha::estimate_contenders(n, cfg, rng);
            est.push_back(e.n_hat);
            // What matters is the throughput the chosen p gives, relative to p = 1/n.
            eff += aloha::finite_throughput(n, e.p) / aloha::finite_throughput(n, 1.0 / n);
        }
        std::sort(est.begin(), est.end());
        const double median = est[est.size() / 2];
        eff /= trials;
        INFO("n = " << n << " median n_hat = " << median << " efficiency = " << eff);
        CHECK(std::abs(median - n) <= std::max(1.0, 0.2 * n));
        CHECK(1.0 / median == Approx(1.0 / n).epsilon(0.2));
        CHECK(eff > 0.9);
    }
}

TEST_CASE("ML contender estimate inverts the idle probability", "[comm][aloha]") {
    // Idle counts set to their expectation for n = 12 recover n = 12.
    const int L = 1000, n = 12;
    std::vector<int> idle;
    double q = 1;
    for (int f = 0; f < 6; ++f) {
        q *= 0.5;
        idle.push_back(static_cast<int>(std::lround(L * std::pow(1 - q, n))));
    }
    CHECK(aloha::ml_contenders(idle, L) == Approx(n).margin(0.5));
    CHECK(aloha::ml_contenders({16, 16, 16}, 16) == 1);  // all idle: only the estimator itself
}

TEST_CASE("Local ALOHA exchange: every robot hears all its neighbours", "[comm][aloha]") {
    CommConfig cfg;
    cfg.slot_time = 0.002;
    SECTION("clique of 6, no loss") {
        std::vector<int> pos(6, 3);
        CommGraph g(pos, 4);
        Rng rng(5);
        const AlohaExchange x = aloha::exchange(g, cfg, rng, nullptr, 1000);
        CHECK(x.complete);
        for (int r = 0; r < 6; ++r) {
            CHECK(x.n_hat[static_cast<std::size_t>(r)] >= 3);
            CHECK(x.n_hat[static_cast<std::size_t>(r)] <= 12);
            CHECK(x.heard_all_slot[static_cast<std::size_t>(r)] > 0);
            for (int s = 0; s < 6; ++s)
                CHECK(x.state_known[static_cast<std::size_t>(r * 6 + s)] == 1);
        }
        CHECK(x.counters.messages == 30);
        CHECK(x.counters.messages_delivered == 30);
        CHECK(x.data_slots == *std::max_element(x.heard_all_slot.begin(), x.heard_all_slot.end()));
        CHECK(x.end == 1000 + (x.beacon_slots + x.data_slots) * 2);
    }
    SECTION("line with an isolated robot, Bernoulli loss") {
        cfg.loss_model = LossModel::bernoulli;
        cfg.loss_rate = 0.3;
        std::vector<int> pos{0, 2, 4, 6, 30};
        CommGraph g(pos, 2);
        Channel ch(cfg, 5, 1, 2);
        Rng rng(6);
        const AlohaExchange x = aloha::exchange(g, cfg, rng, &ch, 0);
        CHECK(x.complete);
        CHECK(x.heard_all_slot[4] == 0);  // nobody to hear
        CHECK(x.state_known[0 * 5 + 1] == 1);
        CHECK(x.state_known[0 * 5 + 2] == 0);  // not a neighbour of 0
        CHECK(x.counters.lost_tries > 0);
    }
    SECTION("mean slots grow with neighbourhood size, reproducibly") {
        double prev = 0;
        for (int n : {2, 4, 8, 16}) {
            std::vector<int> pos(static_cast<std::size_t>(n), 0);
            CommGraph g(pos, 4);
            double mean = 0;
            for (int t = 0; t < 100; ++t) {
                Rng rng = stream(3, static_cast<std::uint64_t>(t), Purpose::medium_access);
                mean += aloha::exchange(g, cfg, rng, nullptr, 0).data_slots;
            }
            mean /= 100;
            CHECK(mean > prev);
            prev = mean;
        }
        std::vector<int> pos(8, 0);
        CommGraph g(pos, 4);
        Rng a(11), b(11);
        CHECK(aloha::exchange(g, cfg, a, nullptr, 0).data_slots ==
              aloha::exchange(g, cfg, b, nullptr, 0).data_slots);
    }
}

TEST_CASE("ALOHA round: exchange, then action passing on local knowledge", "[comm][aloha]") {
    CommConfig cfg;
    cfg.slot_time = 0.001;
    cfg.hop_delay = 0.005;
    cfg.delay_dist = DelayDist::constant;
    std::vector<int> pos{0, 3, 6, 9};
    CommGraph g(pos, 4);
    Channel ch(cfg, 4, 1, 1);
    Rng access(4);
    const AlohaRound r = run_aloha_round({pos, {}, 500, 0}, g, ch, access);
    CHECK(r.round.start == 500);
    CHECK(r.round.decide_at[0] == r.exchange.end);
    CHECK(r.round.decide_at[3] == r.exchange.end + 3 * 5);
    CHECK(r.round.stale_decisions() == 0);  // every robot had its neighbours' states
    CHECK(r.round.latency() == r.exchange.latency() + 15);
    CHECK(r.round.counters.collisions == r.exchange.counters.collisions);
}

TEST_CASE("Local ALOHA exchange beyond 64 robots (no bit masks) hears every neighbour",
          "[comm][aloha]") {
    CommConfig cfg;
    cfg.slot_time = 0.002;
    std::vector<int> pos(70);
    for (std::size_t i = 0; i < pos.size(); ++i) pos[i] = 2 * static_cast<int>(i);
    CommGraph g(pos, 4);  // each robot hears up to two on each side
    Rng a(8), b(8);
    const AlohaExchange x = aloha::exchange(g, cfg, a, nullptr, 0);
    CHECK(x.complete);
    for (int r = 0; r < 70; ++r)
        for (int s = 0; s < 70; ++s) {
            const bool nb = std::abs(r - s) <= 2;
            CHECK(x.state_known[static_cast<std::size_t>(r * 70 + s)] == (nb ? 1 : 0));
        }
    CHECK(x.counters.messages == x.counters.messages_delivered);
    CHECK(aloha::exchange(g, cfg, b, nullptr, 0).data_slots == x.data_slots);  // reproducible
}
