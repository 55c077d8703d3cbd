// core/world/comm/channel.hpp — lossy, delayed wireless links: loss models, per-hop delay,
// retransmission.
//
// A Channel owns the per-link loss state (one Gilbert–Elliott chain per unordered robot
// pair) and two random streams (delays, losses), so a run's messages are reproducible
// and changing the delay model never shifts which transmissions are lost.
//
//   Channel ch(cfg, n_robots, seed, run);
//   HopOutcome h = ch.send_hop(/*from=*/3, /*to=*/2, /*at=*/now, /*bytes=*/40);
//   if (h.delivered) queue.push(h.done, EventType::message_deliver, 2, ...);
//
// Retransmission is stop-and-wait on the hop: try k (k = 1..max_tries) starts at
// at + (k-1)·timeout; the first try that is not lost is delivered after its delay plus
// airtime; when every try is lost the sender gives up at at + max_tries·timeout.
// Simplification: acknowledgements are not lost and a late (slower than the timeout)
// but successful try does not trigger a duplicate.
#pragma once
#include <cstdint>
#include <vector>

#include "core/world/comm/comm_config.hpp"
#include "seqalloc/random.hpp"

namespace seqalloc::comm {

// Two-state Markov loss (Gilbert 1960, Elliott 1963), stepped once per transmission on
// its link. Parameterised by the mean loss and the mean bad-state sojourn:
//   π_B = (loss_rate − good_loss) / (bad_loss − good_loss)   stationary P(bad)
//   r   = P(bad → good)  = 1 / burst_length
//   q   = P(good → bad)  = r · π_B / (1 − π_B)
// so the stationary mean loss is π_B·bad_loss + (1−π_B)·good_loss = loss_rate. With the
// defaults (bad_loss 1, good_loss 0) a burst of consecutive losses is exactly a bad-state
// sojourn, geometric with mean burst_length. Feasible iff q ≤ 1 and 0 ≤ π_B < 1.
struct GilbertParams {
    double p_good_to_bad = 0.0;
    double p_bad_to_good = 1.0;
    double loss_good = 0.0;
    double loss_bad = 1.0;
    double stationary_bad = 0.0;

    static GilbertParams from(double loss_rate, double burst_length, double bad_loss,
                              double good_loss);
    double mean_loss() const noexcept {
        return stationary_bad * loss_bad + (1 - stationary_bad) * loss_good;
    }
};

// Loss process of one link. State is one byte; the first use draws it from the stationary
// distribution, so the mean loss holds from the first transmission on.
class LinkLoss {
public:
    // True when this transmission is lost; steps the link's Markov chain.
    bool lost(LossModel model, double loss_rate, const GilbertParams& ge, Rng& rng) noexcept;

private:
    std::uint8_t state_ = 0;  // 0 = not started, 1 = good, 2 = bad
};

struct HopOutcome {
    Tick start = 0;  // first try
    Tick done = 0;   // delivery tick if delivered, else the give-up tick
    int tries = 0;   // transmissions made (1..max_tries)
    bool delivered = false;
};

struct ChannelStats {
    std::uint64_t transmissions = 0;  // every try
    std::uint64_t lost_tries = 0;     // tries lost on the link
    std::uint64_t hops_delivered = 0;
    std::uint64_t hops_lost = 0;  // hops that gave up after max_tries
    std::uint64_t bytes = 0;      // bytes on air, every try counted
};

class Channel {
public:
    Channel(const CommConfig& cfg, int robots, std::uint64_t seed, std::uint64_t run);
    Channel(const CommConfig& cfg, int robots, Rng delay_rng, Rng loss_rng);

    // One hop from → to starting at tick `at`, with retransmissions.
    HopOutcome send_hop(int from, int to, Tick at, int bytes);

    // One transmission on the link (no retry): true when it gets through. Used by ALOHA,
    // where a collision-free slot can still be lost on the link.
    bool try_link(int from, int to, int bytes);

    // A sample of the random per-hop delay (no airtime), in ticks.
    Tick sample_delay() noexcept;
    // Airtime of `bytes` at the configured bitrate, in ticks, rounded up; 0 when off.
    Tick airtime(int bytes) const noexcept;
    Tick timeout_ticks() const noexcept { return timeout_; }

    const CommConfig& config() const noexcept { return cfg_; }
    const ChannelStats& stats() const noexcept { return stats_; }
    LinkLoss& link(int a, int b) noexcept;

private:
    CommConfig cfg_;
    GilbertParams ge_;
    int n_ = 0;
    Tick timeout_ = 0;
    Rng delay_rng_;
    Rng loss_rng_;
    std::vector<LinkLoss> links_;  // upper triangle of the n × n pair matrix
    ChannelStats stats_;
};

}  // namespace seqalloc::comm
