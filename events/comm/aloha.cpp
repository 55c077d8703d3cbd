// events/comm/aloha.cpp — slotted ALOHA, beacon estimation, local state exchange.
#include "events/comm/aloha.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace seqalloc::comm {
namespace aloha {

double finite_throughput(int contenders, double p) noexcept {
    if (contenders <= 0) return 0.0;
    return contenders * p * std::pow(1.0 - p, contenders - 1);
}

namespace {

// Failures before the first success of Bernoulli(p) trials, by inversion; a double so
// that enormous skips (tiny p) cannot overflow.
double geometric_skip(double log1m_p, Rng& rng) noexcept {
    const double u = 1.0 - rng.uniform();  // (0, 1]
    return std::floor(std::log(u) / log1m_p);
}

// log(1 − p) where slot() needs it; for p ≤ 0 or p ≥ 1 it is not used (and not computed,
// so no pole or domain error is raised).
double log1m(double p) noexcept {
    return p <= 0 || p >= 1 ? 0.0 : std::log1p(-p);
}

// slot() with log1m_p = log1m(p) supplied, so a run of slots at one p computes it once.
SlotOutcome slot(std::uint64_t contenders, double p, double log1m_p, Rng& rng) noexcept {
    if (contenders == 0 || p <= 0) return SlotOutcome::idle;
    if (p >= 1) return contenders == 1 ? SlotOutcome::success : SlotOutcome::collision;
    const double n = static_cast<double>(contenders);
    const double first = geometric_skip(log1m_p, rng);
    if (first >= n) return SlotOutcome::idle;
    const double second = first + 1.0 + geometric_skip(log1m_p, rng);
    return second >= n ? SlotOutcome::success : SlotOutcome::collision;
}

}  // namespace

SlotOutcome slot(std::uint64_t contenders, double p, Rng& rng) noexcept {
    return slot(contenders, p, log1m(p), rng);
}

AlohaCounts simulate(std::uint64_t contenders, double p, std::uint64_t slots, Rng& rng) noexcept {
    AlohaCounts c;
    c.slots = slots;
    const double log1m_p = log1m(p);
    for (std::uint64_t i = 0; i < slots; ++i) {
        switch (slot(contenders, p, log1m_p, rng)) {
            case SlotOutcome::idle:
                ++c.idle;
                break;
            case SlotOutcome::success:
                ++c.success;
                break;
            case SlotOutcome::collision:
                ++c.collision;
                break;
        }
    }
    return c;
}

namespace {

// ml_contenders is a pure function of its arguments and is asked the same question often
// (few idle patterns recur every round): each thread remembers its answers.
struct IdleHash {
    std::size_t operator()(const std::vector<int>& v) const noexcept {
        std::uint64_t h = 0x9e3779b97f4a7c15ULL;
        for (int x : v) h = (h ^ static_cast<std::uint32_t>(x)) * 0x100000001b3ULL;
        return static_cast<std::size_t>(h);
    }
};
struct ContenderMemo {
    int slots = -1, n_max = -1;
    std::unordered_map<std::vector<int>, int, IdleHash> best;
};

int ml_contenders_uncached(const std::vector<int>& idle, int slots_per_frame, int n_max);

}  // namespace

double ml_contenders(const std::vector<int>& idle, int slots_per_frame, int n_max) {
    thread_local ContenderMemo memo;
    if (memo.slots != slots_per_frame || memo.n_max != n_max || memo.best.size() >= 100000) {
        memo.best.clear();
        memo.slots = slots_per_frame;
        memo.n_max = n_max;
    }
    if (const auto it = memo.best.find(idle); it != memo.best.end()) return it->second;
    const int n = ml_contenders_uncached(idle, slots_per_frame, n_max);
    memo.best.emplace(idle, n);
    return n;
}

namespace {

int ml_contenders_uncached(const std::vector<int>& idle, int slots_per_frame, int n_max) {
    // log L(n) = Σ_f idle_f·n·ln(1−q_f) + (L − idle_f)·ln(1 − (1−q_f)^n): a sum of concave
    // functions of n, so an integer ternary search finds the maximum.
    std::vector<double> lqs;
    double q = 1.0;
    for (std::size_t f = 0; f < idle.size(); ++f) {
        q *= 0.5;
        lqs.push_back(std::log1p(-q));
    }
    auto loglik = [&](int n) {
        double ll = 0;
        for (std::size_t f = 0; f < idle.size(); ++f) {
            const int i = idle[f];
            const double lq = lqs[f];
            const int busy = slots_per_frame - i;
            ll += i * n * lq;
            if (busy > 0) {
                const double pb = -std::expm1(n * lq);  // 1 − (1−q)^n
                ll += busy * (pb > 0 ? std::log(pb) : -1e300);
            }
        }
        return ll;
    };
    int lo = 1, hi = std::max(1, n_max);
    while (hi - lo > 2) {
        const int m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
        if (loglik(m1) < loglik(m2))
            lo = m1 + 1;
        else
            hi = m2;  // ties keep the smaller n (plateau when every slot was idle)
    }
    int best = lo;
    for (int n = lo + 1; n <= hi; ++n)
        if (loglik(n) > loglik(best)) best = n;
    return best;
}

}  // namespace

namespace {

// The beacon phase's draws: frame f = 0 .. beacon_frames − 1 has beacon_slots slots, in
// each of which every station beacons with q = 2^(−(f+1)): one draw per station, in
// station order, whatever happened before (so the stream use does not depend on the
// outcome). After each slot's draws, heard(f) reads who beaconed from tx (one entry per
// station).
template <class Heard>
void beacon_draws(const CommConfig& cfg, Rng& rng, std::vector<std::uint8_t>& tx, Heard&& heard) {
    double q = 1.0;
    for (int f = 0; f < cfg.beacon_frames; ++f) {
        q *= 0.5;
        for (int s = 0; s < cfg.beacon_slots; ++s) {
            for (std::uint8_t& t : tx) t = rng.bernoulli(q) ? 1 : 0;
            heard(static_cast<std::size_t>(f));
        }
    }
}

// What one station makes of the beacon phase.
struct BeaconListener {
    std::vector<int> idle;     // per frame: slots in which neither it nor anyone it hears beaconed
    bool heard_other = false;  // decoded some other station's beacon

    explicit BeaconListener(const CommConfig& cfg)
        : idle(static_cast<std::size_t>(cfg.beacon_frames), 0) {}

    // One slot of frame f: `self` = it beaconed, `others` = how many of those it hears did.
    // Half duplex: a station that beacons hears nothing.
    void hear(std::size_t f, bool self, int others) noexcept {
        if (!self && others == 0) ++idle[f];
        if (!self && others == 1) heard_other = true;
    }

    BeaconEstimate estimate(const CommConfig& cfg) const {
        BeaconEstimate e;
        e.idle = idle;
        e.slots = cfg.beacon_frames * cfg.beacon_slots;
        // A station that decoded another's beacon knows it is not alone: n̂ ≥ 2, so p ≤ 1/2.
        // Without this a robot estimating n̂ = 1 would send in every slot and, being half
        // duplex, never hear its neighbours.
        e.n_hat = std::max(ml_contenders(idle, cfg.beacon_slots), heard_other ? 2.0 : 1.0);
        e.p = std::min(1.0, 1.0 / e.n_hat);
        return e;
    }
};

}  // namespace

BeaconEstimate estimate_contenders(int n, const CommConfig& cfg, Rng& rng) {
    // Station 0 is the estimator; it hears the n − 1 others.
    std::vector<std::uint8_t> tx(static_cast<std::size_t>(std::max(n, 0)), 0);
    BeaconListener self(cfg);
    beacon_draws(cfg, rng, tx, [&](std::size_t f) {
        int others = 0;
        for (std::size_t i = 1; i < tx.size(); ++i) others += tx[i];
        self.hear(f, !tx.empty() && tx[0], others);
    });
    return self.estimate(cfg);
}

namespace {
using Neighbours = std::vector<std::vector<int>>;

std::size_t cell(std::size_t n, int r, int s) {
    return static_cast<std::size_t>(r) * n + static_cast<std::size_t>(s);
}

// Beacon phase: all robots in the same slots; robot r hears its neighbours, so it counts a
// slot idle when nobody in its closed neighbourhood beaconed. Sets every robot's n_hat and p.
void beacon_phase(const Neighbours& nb, const CommConfig& cfg, Rng& rng, AlohaExchange& x) {
    const std::size_t N = nb.size();
    std::vector<std::uint8_t> tx(N, 0);
    std::vector<BeaconListener> listener(N, BeaconListener(cfg));
    beacon_draws(cfg, rng, tx, [&](std::size_t f) {
        for (std::size_t r = 0; r < N; ++r) {
            if (tx[r]) {
                ++x.counters.transmissions;
                x.counters.bytes += static_cast<std::uint64_t>(cfg.header_bytes);
            }
            int others = 0;
            for (int o : nb[r]) others += tx[static_cast<std::size_t>(o)];
            listener[r].hear(f, tx[r] != 0, others);
        }
    });
    x.beacon_slots = cfg.beacon_frames * cfg.beacon_slots;
    for (std::size_t r = 0; r < N; ++r) {
        const BeaconEstimate e = listener[r].estimate(cfg);
        x.n_hat[r] = e.n_hat;
        x.p[r] = e.p;
    }
}

// Data phase: each robot with a neighbour still missing its state transmits with its p; a
// receiver hears a slot with exactly one transmitting neighbour (half duplex).
void data_phase(const Neighbours& nb, const CommConfig& cfg, Rng& rng, Channel* channel,
                AlohaExchange& x) {
    const std::size_t N = nb.size();
    const int n = static_cast<int>(N);
    const int state_bytes = cfg.header_bytes + cfg.state_bytes;
    // pending[r]: neighbours still missing r's state; missing[r]: neighbours whose state r lacks.
    std::vector<int> pending(N), missing(N);
    std::vector<std::uint8_t> tx(N, 0);
    int open = 0;  // robots still missing some neighbour's state
    for (std::size_t r = 0; r < N; ++r) {
        pending[r] = missing[r] = static_cast<int>(nb[r].size());
        open += missing[r] > 0;
        x.counters.messages += nb[r].size();
    }
    int slot_no = 0;
    while (open > 0 && slot_no < cfg.max_slots) {
        ++slot_no;
        for (std::size_t r = 0; r < N; ++r) {
            // Only robots with something left to deliver draw, so finished robots stop
            // consuming numbers (and airtime).
            tx[r] = pending[r] > 0 && rng.bernoulli(x.p[r]) ? 1 : 0;
            if (tx[r]) {
                ++x.counters.transmissions;
                x.counters.bytes += static_cast<std::uint64_t>(state_bytes);
            }
        }
        for (int j = 0; j < n; ++j) {
            const auto J = static_cast<std::size_t>(j);
            if (tx[J] || missing[J] == 0) continue;  // half duplex; or nothing left to hear
            int senders = 0, from = -1;
            bool wanted = false;
            for (int o : nb[J]) {
                if (!tx[static_cast<std::size_t>(o)]) continue;
                ++senders;
                from = o;
                wanted = wanted || !x.state_known[cell(N, j, o)];
            }
            if (senders >= 2) {
                if (wanted) ++x.counters.collisions;
                continue;
            }
            if (senders == 0 || x.state_known[cell(N, j, from)]) continue;
            if (channel && !channel->try_link(from, j, state_bytes)) {
                ++x.counters.lost_tries;
                continue;
            }
            x.state_known[cell(N, j, from)] = 1;
            ++x.counters.messages_delivered;
            --pending[static_cast<std::size_t>(from)];
            if (--missing[J] == 0) {
                x.heard_all_slot[J] = slot_no;
                --open;
            }
        }
    }
    x.data_slots = slot_no;
    x.complete = open == 0;
}
}  // namespace

AlohaExchange exchange(const CommGraph& graph, const CommConfig& cfg, Rng& rng, Channel* channel,
                       Tick start) {
    AlohaExchange x;
    const int n = graph.size();
    const auto N = static_cast<std::size_t>(n);
    x.start = x.end = start;
    x.p.assign(N, 1.0);
    x.n_hat.assign(N, 1.0);
    x.heard_all_slot.assign(N, 0);
    x.state_known.assign(N * N, 0);
    x.neighbour.assign(N * N, 0);
    Neighbours nb(N);
    for (int r = 0; r < n; ++r) {
        nb[static_cast<std::size_t>(r)] = graph.neighbors(r);
        x.state_known[cell(N, r, r)] = 1;
        x.neighbour[cell(N, r, r)] = 1;
        for (int s : nb[static_cast<std::size_t>(r)]) x.neighbour[cell(N, r, s)] = 1;
    }
    beacon_phase(nb, cfg, rng, x);
    data_phase(nb, cfg, rng, channel, x);
    x.counters.messages_lost = x.counters.messages - x.counters.messages_delivered;
    x.end =
        start + static_cast<Tick>(x.beacon_slots + x.data_slots) * steps_to_ticks(cfg.slot_time);
    return x;
}

}  // namespace aloha

AlohaRound run_aloha_round(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                           Rng& access) {
    AlohaRound out;
    out.exchange = aloha::exchange(graph, channel.config(), access, &channel, req.start);
    ChainRequest after = req;
    after.start = out.exchange.end;
    out.round =
        run_action_passing(after, graph, channel, out.exchange.state_known, out.exchange.neighbour);
    out.round.start = req.start;
    if (out.round.decide_order.empty()) out.round.end = out.exchange.end;
    out.round.counters += out.exchange.counters;
    return out;
}

}  // namespace seqalloc::comm
