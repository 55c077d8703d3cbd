// core/protocol_layer.cpp — decision rounds whose information travels as messages
// (issue 5; docs/protocols.md). The message schedule of a round comes from the comm
// library (events/comm/); here it is turned into events, and each robot decides, when
// its information has arrived, on an Observation built from what it received.
#include <algorithm>
#include <cmath>

#include "core/protocol_state.hpp"
#include "events/comm/aloha.hpp"
#include "events/comm/comm_graph.hpp"

namespace seqalloc {

void Simulation::set_protocol(const comm::CommConfig& config, std::uint64_t seed, std::uint64_t run,
                              Policy* estimator) {
    if (config.mode == comm::CommMode::ideal) {
        protocol_.reset();
        return;
    }
    protocol_.state = std::make_shared<ProtocolState>(config, info_.robots, seed, run);
    auto& p = *protocol_;
    p.estimator = estimator;
    const auto n = robots_.size();
    p.known_robots.assign(n, robots_);  // everyone starts knowing the start: all at segment 0
    p.known_tasks.assign(n, tasks_);
    p.in_round.assign(n, 0);
    p.decided_view.assign(n, RobotView{});
    p.round_action_of.assign(n, -1);
}

void Simulation::start_protocol_round() {
    ProtocolState& p = *protocol_;
    deciders_.clear();
    for (const RobotView& rv : robots_)
        if (rv.activity == Activity::deciding && !p.in_round[static_cast<std::size_t>(rv.id)]) deciders_.push_back(rv.id);
    if (deciders_.empty()) return;
    ++result_.rounds;
    ++result_.comm.rounds;
    const comm::CommGraph graph(committed_, info_.reach);
    const comm::ChainRequest req{committed_, deciders_, now_, 0};
    if (p.cfg.mode == comm::CommMode::chain) {
        p.round = comm::run_chain_round(req, graph, p.channel);
    } else {
        comm::AlohaRound a = comm::run_aloha_round(req, graph, p.channel, p.access);
        p.round = std::move(a.round);
    }
    const comm::ChainRound& round = p.round;
    p.snap_robots = robots_;
    p.snap_tasks = tasks_;
    std::fill(p.round_action_of.begin(), p.round_action_of.end(), -1);
    round_actions_.clear();
    for (std::size_t i = 0; i < round.messages.size(); ++i) {
        const auto& m = round.messages[i];
        if (m.delivered) queue_.push(std::max(now_, m.deliver), EventType::message_deliver, m.hop_to, static_cast<int>(i));
    }
    // One timer per distinct decision tick; deciders sharing a tick decide in one go, in
    // chain order, as one ideal round would.
    std::vector<Tick>& ticks = p.timer_ticks;
    ticks.clear();
    for (int d : deciders_) {
        p.in_round[static_cast<std::size_t>(d)] = 1;
        ++p.pending;
        ticks.push_back(std::max(now_, round.decide_at[static_cast<std::size_t>(d)]));
    }
    std::sort(ticks.begin(), ticks.end());
    ticks.erase(std::unique(ticks.begin(), ticks.end()), ticks.end());
    for (Tick t : ticks) queue_.push(t, EventType::protocol_timer);
    p.busy_until = std::max(now_, round.end);
    auto& c = result_.comm;
    c.messages += round.counters.messages;
    c.messages_delivered += round.counters.messages_delivered;
    c.messages_lost += round.counters.messages_lost;
    c.transmissions += round.counters.transmissions;
    c.collisions += round.counters.collisions;
    c.bytes += round.counters.bytes;
    p.latencies.push_back(to_steps(round.latency()));
}

void Simulation::protocol_decisions(Policy& policy, EventObserver* observer) {
    ProtocolState& p = *protocol_;
    const comm::ChainRound& round = p.round;
    const int n = static_cast<int>(robots_.size());
    const int k = info_.reach;
    Observation obs;
    obs.scenario = &info_;
    obs.now = now_;
    for (int d : round.decide_order) {
        const auto di = static_cast<std::size_t>(d);
        if (!p.in_round[di] || std::max(now_, round.decide_at[di]) != now_) continue;
        p.in_round[di] = 0;
        --p.pending;
        if (robots_[di].activity != Activity::deciding) continue;
        // What d knows now: fresh states it received this round, stale ones otherwise, and
        // the actions of earlier deciders whose messages reached it.
        auto& known_r = p.known_robots[di];
        auto& known_t = p.known_tasks[di];
        // A state message carries the sender's task window [pos - k, pos + 2k] (Fig. 7);
        // every task behind the rear-most known robot is done. (Every window copies from
        // the same snapshot, so their order does not matter.)
        auto copy_window = [&](int pos) {
            const int lo = std::max(1, pos - k), hi = std::min(info_.segments, pos + 2 * k);
            for (int seg = lo; seg <= hi; ++seg) known_t[static_cast<std::size_t>(seg)] = p.snap_tasks[static_cast<std::size_t>(seg)];
        };
        copy_window(p.snap_robots[di].position);
        int lowest_known = robots_[di].position;
        bool stale = false;
        for (int s = 0; s < n; ++s) {
            const auto si = static_cast<std::size_t>(s);
            if (s == d) continue;
            if (round.knows_state(d, s)) {
                known_r[si] = p.snap_robots[si];
                lowest_known = std::min(lowest_known, p.snap_robots[si].position);
                copy_window(p.snap_robots[si].position);
            } else if (round.expects_state(d, s)) {
                stale = true;
            }
        }
        for (int seg = 1; seg < std::min(lowest_known, info_.segments + 1); ++seg)
            known_t[static_cast<std::size_t>(seg)] = p.snap_tasks[static_cast<std::size_t>(seg)];
        p.obs_robots = known_r;
        p.obs_robots[di] = robots_[di];
        p.obs_tasks = known_t;
        p.obs_earlier.clear();
        for (int s : round.decide_order) {
            const auto si = static_cast<std::size_t>(s);
            if (p.round_action_of[si] < 0) continue;  // not decided yet
            if (!round.knows_action(d, s)) {
                // The action did not arrive: estimate it with the policy itself, from what d
                // knows (§IV-B: robot i estimates the others' actions with the base policy).
                stale = true;
                estimate_action(s, obs, policy);
                continue;
            }
            p.obs_robots[si] = p.decided_view[si];
            known_r[si] = p.decided_view[si];
            const int seg = p.decided_view[si].task_segment;
            if (seg >= 0) {
                p.obs_tasks[static_cast<std::size_t>(seg)].status = TaskStatus::assigned;
                p.obs_tasks[static_cast<std::size_t>(seg)].holder = s;
            }
            p.obs_earlier.push_back(round_actions_[static_cast<std::size_t>(p.round_action_of[si])]);
        }
        obs.robots = p.obs_robots;
        obs.tasks = p.obs_tasks;
        obs.self = d;
        obs.earlier = p.obs_earlier;
        obs.round_index = static_cast<int>(p.obs_earlier.size());
        result_.comm.stale_decisions += stale ? 1 : 0;
        result_.comm.protocol_wait_steps += to_steps(now_ - robots_[di].since);
        p.round_action_of[di] = static_cast<int>(round_actions_.size());
        decide(d, obs, policy, observer);
        p.decided_view[di] = robots_[di];
    }
}

void Simulation::estimate_action(int s, const Observation& base, Policy& policy) {
    ProtocolState& p = *protocol_;
    const auto si = static_cast<std::size_t>(s);
    Observation est = base;
    est.robots = p.obs_robots;
    est.tasks = p.obs_tasks;
    est.self = s;
    est.earlier = {};
    est.round_index = 0;
    RobotView& view = p.obs_robots[si];
    view.activity = Activity::deciding;  // as d last knew it, about to decide
    view.action_target = view.position;
    ActionList& guesses = proposals_;  // free between decisions
    guesses.clear();
    (p.estimator ? *p.estimator : policy).rank(est, guesses);
    for (const Action& a : guesses) {
        if (local_rejection(view.position, a, p.obs_tasks) != Rejection::none) continue;
        const int target = view.position + a.forward;
        view.action_target = target;
        if (a.take_task) {
            view.task_segment = target;
            p.obs_tasks[static_cast<std::size_t>(target)].status = TaskStatus::assigned;
            p.obs_tasks[static_cast<std::size_t>(target)].holder = s;
        }
        break;
    }
    ++result_.comm.estimated_actions;
}

void Simulation::finish_protocol_stats() {
    ProtocolState& p = *protocol_;
    if (p.latencies.empty()) return;
    double sum = 0;
    for (double l : p.latencies) sum += l;
    result_.comm.latency_mean_steps = sum / static_cast<double>(p.latencies.size());
    std::vector<double> sorted = p.latencies;
    std::sort(sorted.begin(), sorted.end());
    // Nearest-rank p95.
    const auto rank = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(sorted.size())));
    result_.comm.latency_p95_steps = sorted[std::max<std::size_t>(rank, 1) - 1];
}

}  // namespace seqalloc
