// core/world/comm/aloha.cpp — slotted ALOHA, beacon estimation, local state exchange.
#include "core/world/comm/aloha.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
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

// log(1 − (1−q_f)^n) for q_f = 2^(−f−1), by frame f and n = 0 .. n_max: the only
// transcendental part of the likelihood, the same for every call with as many frames.
// Computed once per thread by the very expressions the likelihood used to evaluate per
// call (−1e300 where the probability underflows to 0), so the sums, and the maximum,
// are bit for bit the same.
struct BusyLogTable {
    std::vector<double> lq;   // per frame: log(1 − q_f)
    std::vector<double> log;  // [f · (n_max + 1) + n]
    int n_max = -1;

    const double* frame(std::size_t f) const noexcept {
        return log.data() + f * static_cast<std::size_t>(n_max + 1);
    }
    void ensure(std::size_t frames, int n) {
        if (frames <= lq.size() && n <= n_max) return;
        const std::size_t nf = std::max(frames, lq.size());
        n_max = std::max(n, n_max);
        lq.clear();
        double q = 1.0;
        for (std::size_t f = 0; f < nf; ++f) {
            q *= 0.5;
            lq.push_back(std::log1p(-q));
        }
        log.assign(nf * static_cast<std::size_t>(n_max + 1), 0.0);
        for (std::size_t f = 0; f < nf; ++f)
            for (int k = 0; k <= n_max; ++k) {
                const double pb = -std::expm1(k * lq[f]);  // 1 − (1−q)^k
                log[f * static_cast<std::size_t>(n_max + 1) + static_cast<std::size_t>(k)] =
                    pb > 0 ? std::log(pb) : -1e300;
            }
    }
};

int ml_contenders_uncached(const std::vector<int>& idle, int slots_per_frame, int n_max) {
    // log L(n) = Σ_f idle_f·n·ln(1−q_f) + (L − idle_f)·ln(1 − (1−q_f)^n): a sum of concave
    // functions of n, so an integer ternary search finds the maximum.
    thread_local BusyLogTable table;
    table.ensure(idle.size(), std::max(1, n_max));
    const std::vector<double>& lqs = table.lq;
    auto loglik = [&](int n) {
        double ll = 0;
        for (std::size_t f = 0; f < idle.size(); ++f) {
            const int i = idle[f];
            const double lq = lqs[f];
            const int busy = slots_per_frame - i;
            ll += i * n * lq;
            if (busy > 0) ll += busy * table.frame(f)[n];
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
// outcome); an absent station (nonzero in `absent`, empty = none) neither beacons nor draws.
// After each slot's draws, heard(f) reads who beaconed from tx (one entry per station).
template <class Heard>
void beacon_draws(const CommConfig& cfg, Rng& rng, std::vector<std::uint8_t>& tx,
                  std::span<const std::uint8_t> absent, Heard&& heard) {
    double q = 1.0;
    for (int f = 0; f < cfg.beacon_frames; ++f) {
        q *= 0.5;
        for (int s = 0; s < cfg.beacon_slots; ++s) {
            if (absent.empty()) {
                for (std::uint8_t& t : tx) t = rng.bernoulli(q) ? 1 : 0;
            } else {
                for (std::size_t i = 0; i < tx.size(); ++i)
                    tx[i] = !absent[i] && rng.bernoulli(q) ? 1 : 0;
            }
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

    // A station that decoded another's beacon knows it is not alone: n̂ ≥ 2, so p ≤ 1/2.
    // Without this a robot estimating n̂ = 1 would send in every slot and, being half
    // duplex, never hear its neighbours.
    double n_hat(const CommConfig& cfg) const {
        return std::max(ml_contenders(idle, cfg.beacon_slots), heard_other ? 2.0 : 1.0);
    }
    void reset() noexcept {
        std::fill(idle.begin(), idle.end(), 0);
        heard_other = false;
    }

    BeaconEstimate estimate(const CommConfig& cfg) const {
        BeaconEstimate e;
        e.idle = idle;
        e.slots = cfg.beacon_frames * cfg.beacon_slots;
        e.n_hat = n_hat(cfg);
        e.p = std::min(1.0, 1.0 / e.n_hat);
        return e;
    }
};

}  // namespace

BeaconEstimate estimate_contenders(int n, const CommConfig& cfg, Rng& rng) {
    // Station 0 is the estimator; it hears the n − 1 others.
    std::vector<std::uint8_t> tx(static_cast<std::size_t>(std::max(n, 0)), 0);
    BeaconListener self(cfg);
    beacon_draws(cfg, rng, tx, {}, [&](std::size_t f) {
        int others = 0;
        for (std::size_t i = 1; i < tx.size(); ++i) others += tx[i];
        self.hear(f, !tx.empty() && tx[0], others);
    });
    return self.estimate(cfg);
}

namespace {

std::size_t cell(std::size_t n, int r, int s) {
    return static_cast<std::size_t>(r) * n + static_cast<std::size_t>(s);
}

// One exchange's working storage on this thread, reused from round to round.
struct ExchangeScratch {
    std::vector<std::uint8_t> tx;
    std::vector<BeaconListener> listener;
    std::vector<int> pending, missing;
};
ExchangeScratch& exchange_scratch() {
    thread_local ExchangeScratch s;
    return s;
}

// What both data phases (neighbour lists, bit masks) share: who still has a state to deliver
// or to hear, the slot loop, one slot's draws, and what a delivery changes. The draws, their
// order and every outcome are the same whichever representation calls them.
struct DataPhase {
    const CommConfig& cfg;
    AlohaExchange& x;
    // pending[r]: neighbours still missing r's state; missing[r]: neighbours whose state r lacks.
    std::vector<int>& pending = exchange_scratch().pending;
    std::vector<int>& missing = exchange_scratch().missing;
    const int state_bytes = cfg.header_bytes + cfg.state_bytes;
    int open = 0;  // robots still missing some neighbour's state
    int slot_no = 0;

    DataPhase(const CommConfig& c, AlohaExchange& ex, std::size_t robots) : cfg(c), x(ex) {
        pending.resize(robots);
        missing.resize(robots);
    }
    // Robot r with `degree` neighbours, before the first slot.
    void start(std::size_t r, int degree) {
        pending[r] = missing[r] = degree;
        open += degree > 0;
        x.counters.messages += static_cast<std::uint64_t>(degree);
    }
    // The slots until every robot holds its neighbours' states or max_slots have passed;
    // `slot()` plays one.
    template <class Slot>
    void run(Slot&& slot) {
        while (open > 0 && slot_no < cfg.max_slots) {
            ++slot_no;
            slot();
        }
        x.data_slots = slot_no;
        x.complete = open == 0;
    }
    // One slot's draws, in robot order: only robots with something left to deliver draw, so
    // finished robots stop consuming numbers (and airtime); send(r) for each that transmits.
    template <class Send>
    void draw(Rng& rng, Send&& send) {
        std::uint64_t sent = 0;
        for (std::size_t r = 0; r < pending.size(); ++r)
            if (pending[r] > 0 && rng.bernoulli(x.p[r])) {
                send(r);
                ++sent;
            }
        x.counters.transmissions += sent;
        x.counters.bytes += sent * static_cast<std::uint64_t>(state_bytes);
    }
    // Robot j decodes the state of `from`, which it lacks; false when the channel loses it.
    bool deliver(Channel* channel, int from, int j) {
        if (channel && !channel->try_link(from, j, state_bytes)) {
            ++x.counters.lost_tries;
            return false;
        }
        const auto J = static_cast<std::size_t>(j);
        x.state_known[cell(pending.size(), j, from)] = 1;
        ++x.counters.messages_delivered;
        --pending[static_cast<std::size_t>(from)];
        if (--missing[J] == 0) {
            x.heard_all_slot[J] = slot_no;
            --open;
        }
        return true;
    }
};

// Beacon phase: all robots in the same slots; robot r hears its neighbours, so it counts a
// slot idle when nobody in its closed neighbourhood beaconed. Sets every robot's n_hat and p.
void beacon_phase(const CommGraph& nb, const CommConfig& cfg, Rng& rng, AlohaExchange& x) {
    const auto N = static_cast<std::size_t>(nb.size());
    ExchangeScratch& sc = exchange_scratch();
    std::vector<std::uint8_t>& tx = sc.tx;
    tx.assign(N, 0);
    std::vector<BeaconListener>& listener = sc.listener;
    if (listener.empty() ||
        listener.front().idle.size() != static_cast<std::size_t>(std::max(cfg.beacon_frames, 0)))
        listener.clear();
    listener.resize(N, BeaconListener(cfg));
    for (BeaconListener& l : listener) l.reset();
    beacon_draws(cfg, rng, tx, nb.absent_mask(), [&](std::size_t f) {
        for (std::size_t r = 0; r < N; ++r) {
            if (tx[r]) {
                ++x.counters.transmissions;
                x.counters.bytes += static_cast<std::uint64_t>(cfg.header_bytes);
            }
            int others = 0;
            for (int o : nb.neighbours(static_cast<int>(r)))
                others += tx[static_cast<std::size_t>(o)];
            listener[r].hear(f, tx[r] != 0, others);
        }
    });
    x.beacon_slots = cfg.beacon_frames * cfg.beacon_slots;
    for (std::size_t r = 0; r < N; ++r) {
        x.n_hat[r] = listener[r].n_hat(cfg);
        x.p[r] = std::min(1.0, 1.0 / x.n_hat[r]);
    }
}

// Data phase: each robot with a neighbour still missing its state transmits with its p; a
// receiver hears a slot with exactly one transmitting neighbour (half duplex).
void data_phase(const CommGraph& nb, const CommConfig& cfg, Rng& rng, Channel* channel,
                AlohaExchange& x) {
    const auto N = static_cast<std::size_t>(nb.size());
    const int n = nb.size();
    DataPhase dp(cfg, x, N);
    std::vector<std::uint8_t>& tx = exchange_scratch().tx;
    tx.assign(N, 0);
    for (std::size_t r = 0; r < N; ++r) dp.start(r, nb.degree(static_cast<int>(r)));
    dp.run([&] {
        std::fill(tx.begin(), tx.end(), 0);
        dp.draw(rng, [&](std::size_t r) { tx[r] = 1; });
        for (int j = 0; j < n; ++j) {
            const auto J = static_cast<std::size_t>(j);
            if (tx[J] || dp.missing[J] == 0) continue;  // half duplex; or nothing left to hear
            int senders = 0, from = -1;
            bool wanted = false;
            for (int o : nb.neighbours(j)) {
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
            dp.deliver(channel, from, j);
        }
    });
}
// Up to 64 robots: the same two phases on bit masks (bit s of a mask = robot s), so a
// slot costs the draws and a mask test per robot instead of a walk over every neighbour
// list. The draws, their order and every outcome are those of the loops above.
using Mask = std::uint64_t;
constexpr std::size_t kMaskRobots = 64;

Mask bit(int r) noexcept {
    return Mask{1} << static_cast<unsigned>(r);
}
// 0, 1, or 2 for two or more bits set: all a listener needs (no popcount instruction in
// the baseline x86-64 target).
int none_one_many(Mask m) noexcept {
    return m == 0 ? 0 : (m & (m - 1)) == 0 ? 1 : 2;
}

// `present`: bit r set unless robot r is absent (it neither beacons nor draws).
void beacon_phase_masks(const std::vector<Mask>& nb, Mask present, const CommConfig& cfg, Rng& rng,
                        AlohaExchange& x) {
    const int n = static_cast<int>(nb.size());
    ExchangeScratch& sc = exchange_scratch();
    std::vector<BeaconListener>& listener = sc.listener;
    if (listener.empty() ||
        listener.front().idle.size() != static_cast<std::size_t>(std::max(cfg.beacon_frames, 0)))
        listener.clear();
    listener.resize(nb.size(), BeaconListener(cfg));
    for (BeaconListener& l : listener) l.reset();
    double q = 1.0;
    for (int f = 0; f < cfg.beacon_frames; ++f) {
        q *= 0.5;
        for (int slot_no = 0; slot_no < cfg.beacon_slots; ++slot_no) {
            Mask tx = 0;
            std::uint64_t sent = 0;
            for (int r = 0; r < n; ++r)
                if ((present & bit(r)) != 0 && rng.bernoulli(q)) {
                    tx |= bit(r);
                    ++sent;
                }
            x.counters.transmissions += sent;
            x.counters.bytes += sent * static_cast<std::uint64_t>(cfg.header_bytes);
            for (int r = 0; r < n; ++r)
                listener[static_cast<std::size_t>(r)].hear(
                    static_cast<std::size_t>(f), (tx & bit(r)) != 0,
                    none_one_many(tx & nb[static_cast<std::size_t>(r)]));
        }
    }
    x.beacon_slots = cfg.beacon_frames * cfg.beacon_slots;
    for (std::size_t r = 0; r < nb.size(); ++r) {
        x.n_hat[r] = listener[r].n_hat(cfg);
        x.p[r] = std::min(1.0, 1.0 / x.n_hat[r]);
    }
}

void data_phase_masks(const std::vector<Mask>& nb, const CommConfig& cfg, Rng& rng,
                      Channel* channel, AlohaExchange& x) {
    const std::size_t N = nb.size();
    const int n = static_cast<int>(N);
    DataPhase dp(cfg, x, N);
    std::array<Mask, kMaskRobots> known{};  // per robot: the states it holds
    for (std::size_t r = 0; r < N; ++r) {
        dp.start(r, std::popcount(nb[r]));
        known[r] = bit(static_cast<int>(r));
    }
    dp.run([&] {
        Mask tx = 0;
        dp.draw(rng, [&](std::size_t r) { tx |= bit(static_cast<int>(r)); });
        for (int j = 0; j < n; ++j) {
            const auto J = static_cast<std::size_t>(j);
            if ((tx & bit(j)) || dp.missing[J] == 0) continue;  // half duplex; or nothing to hear
            const Mask heard = tx & nb[J];
            if (heard == 0) continue;
            if ((heard & (heard - 1)) != 0) {  // two or more senders: a collision
                if (heard & ~known[J]) ++x.counters.collisions;
                continue;
            }
            const int from = std::countr_zero(heard);
            if (known[J] & heard) continue;
            if (dp.deliver(channel, from, j)) known[J] |= heard;
        }
    });
}

}  // namespace

void exchange(const CommGraph& graph, const CommConfig& cfg, Rng& rng, Channel* channel, Tick start,
              AlohaExchange& x) {
    const int n = graph.size();
    const auto N = static_cast<std::size_t>(n);
    x.start = x.end = start;
    x.beacon_slots = x.data_slots = 0;
    x.complete = true;
    x.counters = RoundCounters{};
    x.p.assign(N, 1.0);
    x.n_hat.assign(N, 1.0);
    x.heard_all_slot.assign(N, 0);
    x.state_known.assign(N * N, 0);
    x.neighbour.assign(N * N, 0);
    for (int r = 0; r < n; ++r) {
        x.state_known[cell(N, r, r)] = 1;
        x.neighbour[cell(N, r, r)] = 1;
        for (int s : graph.neighbours(r)) x.neighbour[cell(N, r, s)] = 1;
    }
    if (N <= kMaskRobots) {
        thread_local std::vector<Mask> nb;
        nb.assign(N, 0);
        Mask present = ~Mask{0};
        for (int r = 0; r < n; ++r) {
            for (int s : graph.neighbours(r)) nb[static_cast<std::size_t>(r)] |= bit(s);
            if (graph.absent(r)) present &= ~bit(r);
        }
        beacon_phase_masks(nb, present, cfg, rng, x);
        data_phase_masks(nb, cfg, rng, channel, x);
    } else {
        beacon_phase(graph, cfg, rng, x);
        data_phase(graph, cfg, rng, channel, x);
    }
    // An absent robot does not contend (it has no neighbour, so it never drew).
    if (graph.any_absent())
        for (int r = 0; r < n; ++r)
            if (graph.absent(r)) x.p[static_cast<std::size_t>(r)] = 0.0;
    x.counters.messages_lost = x.counters.messages - x.counters.messages_delivered;
    x.end =
        start + static_cast<Tick>(x.beacon_slots + x.data_slots) * steps_to_ticks(cfg.slot_time);
}

AlohaExchange exchange(const CommGraph& graph, const CommConfig& cfg, Rng& rng, Channel* channel,
                       Tick start) {
    AlohaExchange x;
    exchange(graph, cfg, rng, channel, start, x);
    return x;
}

}  // namespace aloha

void run_aloha_round(const ChainRequest& req, const CommGraph& graph, Channel& channel, Rng& access,
                     AlohaRound& out) {
    aloha::exchange(graph, channel.config(), access, &channel, req.start, out.exchange);
    ChainRequest after = req;
    after.start = out.exchange.end;
    run_action_passing(after, graph, channel, out.exchange.state_known, out.exchange.neighbour,
                       out.round);
    out.round.start = req.start;
    if (out.round.decide_order.empty()) out.round.end = out.exchange.end;
    out.round.counters += out.exchange.counters;
}

AlohaRound run_aloha_round(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                           Rng& access) {
    AlohaRound out;
    run_aloha_round(req, graph, channel, access, out);
    return out;
}

}  // namespace seqalloc::comm
