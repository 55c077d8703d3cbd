// core/world/comm/aloha.hpp — slotted ALOHA (§V-B): per-slot collisions, beacon-based
// estimation of the number of contenders, and a local state exchange among neighbours.
//
// A slot succeeds for a receiver iff exactly one of the stations it hears transmits
// (and it does not transmit itself: half duplex). With N contenders each sending with
// probability p, S = N p (1−p)^(N−1) → G e^(−G) for N → ∞ at offered load G = N p.
//
//   Rng rng = stream(seed, run, Purpose::medium_access);   // core/base/streams.hpp
//   AlohaCounts c = aloha::simulate(/*contenders=*/10000, /*p=*/1e-4, /*slots=*/1'000'000, rng);
//   c.throughput();                                     // ≈ 1·e^(−1)
//   BeaconEstimate e = aloha::estimate_contenders(12, cfg, rng);   // e.p ≈ 1/12
//   AlohaExchange x = aloha::exchange(graph, cfg, rng, &channel, now);
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/world/comm/chain_protocol.hpp"
#include "core/world/comm/channel.hpp"
#include "core/world/comm/comm_graph.hpp"
#include "seqalloc/random.hpp"

namespace seqalloc::comm {

enum class SlotOutcome : std::uint8_t { idle = 0, success = 1, collision = 2 };

struct AlohaCounts {
    std::uint64_t slots = 0, idle = 0, success = 0, collision = 0;
    double throughput() const noexcept {
        return slots ? static_cast<double>(success) / static_cast<double>(slots) : 0.0;
    }
};

struct BeaconEstimate {
    double n_hat = 1;       // estimated contenders, the estimating station included (≥ 1)
    double p = 1;           // chosen transmission probability, min(1, 1/n_hat)
    int slots = 0;          // beacon slots spent
    std::vector<int> idle;  // idle slots seen per frame
};

// Result of one local exchange: every robot broadcasts its state until each neighbour
// has it. Transmitters stop once all their neighbours have heard them (an implicit
// acknowledgement: a simplification, see docs/protocols.md).
struct AlohaExchange {
    Tick start = 0;
    Tick end = 0;  // every robot heard all its neighbours (or the slot cap)
    int beacon_slots = 0;
    int data_slots = 0;         // slots until the last robot heard its last neighbour
    bool complete = true;       // false when the slot cap stopped it
    std::vector<double> p;      // per robot: transmission probability chosen
    std::vector<double> n_hat;  // per robot: contender estimate (closed neighbourhood)
    // Per robot: the data slot (1-based) when it had every neighbour, 0 if none was needed.
    std::vector<int> heard_all_slot;
    std::vector<std::uint8_t>
        state_known;  // robots × robots: [r·n + s] r received s's state (r = s set)
    std::vector<std::uint8_t> neighbour;  // robots × robots: s is a neighbour of r, or s = r
    RoundCounters counters;

    Tick latency() const noexcept { return end - start; }
};

namespace aloha {

inline double theory_throughput(double G) noexcept {
    return G * std::exp(-G);
}
double finite_throughput(int contenders, double p) noexcept;  // N p (1−p)^(N−1)

// One slot with N independent contenders sending with probability p. Draws the index of
// the first and second transmitter by geometric skips, so a slot costs O(1) whatever N.
SlotOutcome slot(std::uint64_t contenders, double p, Rng& rng) noexcept;

AlohaCounts simulate(std::uint64_t contenders, double p, std::uint64_t slots, Rng& rng) noexcept;

// Offered load G per slot spread over `contenders` stations (p = G / contenders).
inline AlohaCounts simulate_load(double G, std::uint64_t slots, Rng& rng,
                                 std::uint64_t contenders = 100000) noexcept {
    return simulate(contenders, G / static_cast<double>(contenders), slots, rng);
}

// Beacon phase among n stations in one collision domain: frame f = 1..beacon_frames has
// beacon_slots slots, in which each station beacons with q_f = 2^(−f). Everyone sees the
// same idle/busy pattern (a sender knows its slot is busy): the estimate is the
// maximum-likelihood n given the idle counts, P(idle in frame f) = (1−q_f)^n, raised to
// 2 when the station decoded another's beacon (so a half-duplex station never picks p = 1
// beside a neighbour).
BeaconEstimate estimate_contenders(int n, const CommConfig& cfg, Rng& rng);

// Maximum-likelihood n̂ from idle counts of frames with q_f = 2^(−f), slots per frame.
double ml_contenders(const std::vector<int>& idle, int slots_per_frame, int n_max = 4096);

// Local state exchange over the communication graph: beacon phase per closed
// neighbourhood, then slotted ALOHA with p_i = 1/n̂_i. `channel` (may be null: no link
// loss) filters receptions in collision-free slots. Slot length cfg.slot_time.
// A robot absent from the graph (CommGraph::absent, a failed one) does not beacon, contend
// or listen: it draws nothing, its p is 0 and it has no neighbour, so nobody expects its state.
AlohaExchange exchange(const CommGraph& graph, const CommConfig& cfg, Rng& rng, Channel* channel,
                       Tick start);
// The same into `x` (its storage reused).
void exchange(const CommGraph& graph, const CommConfig& cfg, Rng& rng, Channel* channel, Tick start,
              AlohaExchange& x);

}  // namespace aloha

// comm = aloha, one decision round: the local exchange, then action passing among the
// deciders (Fig. 14's sequential updates, here over a single group) on that knowledge.
// The returned ChainRound starts at `req.start` and holds the exchange's counters too.
// `req.absent` must be the mask `graph` was built with (absent robots take no part).
struct AlohaRound {
    AlohaExchange exchange;
    ChainRound round;
};
AlohaRound run_aloha_round(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                           Rng& access);
// The same into `out` (its storage reused: no allocation once it has grown).
void run_aloha_round(const ChainRequest& req, const CommGraph& graph, Channel& channel, Rng& access,
                     AlohaRound& out);

}  // namespace seqalloc::comm
