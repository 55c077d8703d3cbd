// core/world/comm/channel.cpp — loss models, delay sampling and stop-and-wait retransmission.
#include "core/world/comm/channel.hpp"

#include <algorithm>
#include <cmath>

#include "core/base/streams.hpp"

namespace seqalloc::comm {

GilbertParams GilbertParams::from(double loss_rate, double burst_length, double bad_loss,
                                  double good_loss) {
    GilbertParams g;
    g.loss_bad = bad_loss;
    g.loss_good = good_loss;
    const double span = bad_loss - good_loss;
    g.stationary_bad = span > 0 ? std::clamp((loss_rate - good_loss) / span, 0.0, 1.0) : 0.0;
    g.p_bad_to_good = 1.0 / std::max(1.0, burst_length);
    g.p_good_to_bad = g.stationary_bad < 1.0
                          ? g.p_bad_to_good * g.stationary_bad / (1.0 - g.stationary_bad)
                          : 1.0;
    return g;
}

bool LinkLoss::lost(LossModel model, double loss_rate, const GilbertParams& ge, Rng& rng) noexcept {
    switch (model) {
        case LossModel::none:
            return false;
        case LossModel::bernoulli:
            return rng.bernoulli(loss_rate);
        case LossModel::gilbert:
            // Step first (from the stationary draw on first use), then lose with the
            // state's probability: P(lost) = π_B h + (1-π_B) g on every transmission.
            if (state_ == 0) {
                state_ = rng.bernoulli(ge.stationary_bad) ? 2 : 1;
            } else if (state_ == 1) {
                if (rng.bernoulli(ge.p_good_to_bad)) state_ = 2;
            } else {
                if (rng.bernoulli(ge.p_bad_to_good)) state_ = 1;
            }
            return rng.bernoulli(state_ == 2 ? ge.loss_bad : ge.loss_good);
    }
    return false;
}

Channel::Channel(const CommConfig& cfg, int robots, std::uint64_t seed, std::uint64_t run)
    : Channel(cfg, robots, stream(seed, run, Purpose::message_delay),
              stream(seed, run, Purpose::link_loss)) {}

Channel::Channel(const CommConfig& cfg, int robots, Rng delay_rng, Rng loss_rng)
    : cfg_(cfg),
      ge_(GilbertParams::from(cfg.loss_rate, cfg.burst_length, cfg.bad_loss, cfg.good_loss)),
      n_(std::max(robots, 0)),
      timeout_(std::max<Tick>(1, steps_to_ticks(cfg.timeout))),
      delay_rng_(delay_rng),
      loss_rng_(loss_rng),
      links_(static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_)) {}

LinkLoss& Channel::link(int a, int b) noexcept {
    // Radio links are reciprocal: both directions share one loss state.
    const auto lo = static_cast<std::size_t>(std::min(a, b));
    const auto hi = static_cast<std::size_t>(std::max(a, b));
    return links_[lo * static_cast<std::size_t>(n_) + hi];
}

Tick Channel::sample_delay() noexcept {
    const double mean = cfg_.hop_delay;
    if (mean <= 0) return 0;  // no draw: zero delay consumes no random numbers
    double steps = mean;
    switch (cfg_.delay_dist) {
        case DelayDist::constant:
            break;
        case DelayDist::exponential:
            steps = delay_rng_.exponential(mean);
            break;
        case DelayDist::uniform:
            steps = 2.0 * mean * delay_rng_.uniform();
            break;
    }
    return steps_to_ticks(steps);
}

Tick Channel::airtime(int bytes) const noexcept {
    if (cfg_.bitrate <= 0 || bytes <= 0) return 0;
    const double steps = 8.0 * bytes / cfg_.bitrate / cfg_.step_seconds;
    // Rounded up: a frame on air occupies at least one tick.
    return static_cast<Tick>(std::ceil(steps * static_cast<double>(kTicksPerStep) - 1e-9));
}

bool Channel::try_link(int from, int to, int bytes) {
    ++stats_.transmissions;
    stats_.bytes += static_cast<std::uint64_t>(std::max(bytes, 0));
    const bool lost = link(from, to).lost(cfg_.loss_model, cfg_.loss_rate, ge_, loss_rng_);
    if (lost) ++stats_.lost_tries;
    return !lost;
}

HopOutcome Channel::send_hop(int from, int to, Tick at, int bytes) {
    HopOutcome h;
    h.start = at;
    const Tick air = airtime(bytes);
    for (int k = 0; k < cfg_.max_tries; ++k) {
        const Tick t = at + static_cast<Tick>(k) * timeout_;
        ++h.tries;
        // One delay draw per try, lost or not: a lost frame was still sent.
        const Tick d = sample_delay();
        if (try_link(from, to, bytes)) {
            h.delivered = true;
            h.done = t + d + air;
            ++stats_.hops_delivered;
            return h;
        }
    }
    h.done = at + static_cast<Tick>(cfg_.max_tries) * timeout_;
    ++stats_.hops_lost;
    return h;
}

}  // namespace seqalloc::comm
