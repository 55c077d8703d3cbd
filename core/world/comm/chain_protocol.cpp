// core/world/comm/chain_protocol.cpp — state aggregation (Fig. 6) and action passing (Fig. 3).
#include "core/world/comm/chain_protocol.hpp"

#include <algorithm>
#include <array>
#include <span>

namespace seqalloc::comm {

int ChainRound::stale_decisions() const noexcept {
    int stale = 0;
    for (std::size_t i = 0; i < decide_order.size(); ++i) {
        const int r = decide_order[i];
        bool ok = true;
        for (int s = 0; s < robots && ok; ++s)
            if (s != r && expects_state(r, s) && !knows_state(r, s)) ok = false;
        for (std::size_t j = 0; j < i && ok; ++j)
            if (!action_known[idx(r, decide_order[j])]) ok = false;
        stale += ok ? 0 : 1;
    }
    return stale;
}

namespace {

using Matrix = std::vector<std::uint8_t>;

struct Builder {
    const CommGraph& graph;
    Channel& channel;
    ChainRound& round;
    int n;

    std::size_t at(int r, int s) const {
        return static_cast<std::size_t>(r) * static_cast<std::size_t>(n) +
               static_cast<std::size_t>(s);
    }

    int bytes(int states, int actions) const {
        const CommConfig& c = channel.config();
        return c.header_bytes + states * c.state_bytes + actions * c.action_bytes;
    }

    // Send one logical message src → dst at tick t over the fewest-hop route. Returns
    // whether it arrived and writes the tick the receiver proceeds at to `done`.
    bool send(MessageKind kind, int src, int dst, Tick t, int states, int actions, Tick& done) {
        const int id = static_cast<int>(round.counters.messages++);
        const int b = bytes(states, actions);
        // Direct link (the usual case: chain neighbours) without a BFS; else fewest hops.
        const bool linked = graph.linked(src, dst);
        const std::array<int, 2> direct{src, dst};
        thread_local std::vector<int> routed;  // storage reused from message to message
        if (!linked) graph.route(src, dst, routed);
        const std::span<const int> path = linked ? std::span<const int>(direct) : routed;
        if (path.size() < 2) {
            // No route (the graph is split): nothing is sent; the receiver waits out the
            // retry budget, as for a hop that gave up.
            MessageHop h{
                kind, id,  src,    dst,
                src,  dst, t,      t + channel.config().max_tries * channel.timeout_ticks(),
                b,    0,   states, actions,
                false};
            round.messages.push_back(h);
            ++round.counters.messages_lost;
            done = h.deliver;
            return false;
        }
        for (std::size_t k = 0; k + 1 < path.size(); ++k) {
            const HopOutcome o = channel.send_hop(path[k], path[k + 1], t, b);
            round.messages.push_back(MessageHop{kind, id, src, dst, path[k], path[k + 1], o.start,
                                                o.done, b, o.tries, states, actions, o.delivered});
            round.counters.transmissions += static_cast<std::uint64_t>(o.tries);
            round.counters.lost_tries +=
                static_cast<std::uint64_t>(o.delivered ? o.tries - 1 : o.tries);
            round.counters.bytes +=
                static_cast<std::uint64_t>(o.tries) * static_cast<std::uint64_t>(b);
            t = o.done;
            if (!o.delivered) {
                ++round.counters.messages_lost;
                done = t;
                return false;
            }
        }
        ++round.counters.messages_delivered;
        done = t;
        return true;
    }
};

// Every field of `r` reset for a round of n robots from `start`, its storage kept.
void init_round(ChainRound& r, int n, Tick start) {
    r.robots = n;
    r.start = r.aggregation_done = r.end = start;
    r.messages.clear();
    r.decide_at.assign(static_cast<std::size_t>(n), -1);
    r.decide_order.clear();
    r.state_known.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
    r.action_known.assign(r.state_known.size(), 0);
    r.state_expected.clear();
    r.counters = RoundCounters{};
}

// Phase 2 over `chain` (robot ids, rear to front), head ready at `t`; `know` holds what
// every robot holds when it starts.
void pass_actions(Builder& b, const std::vector<int>& chain, RoundKnowledge& know, Tick t,
                  Tick decide_ticks) {
    ChainRound& round = b.round;
    const int n = b.n;
    for (std::size_t j = 0; j < chain.size(); ++j) {
        const int r = chain[j];
        if (know.decides[static_cast<std::size_t>(r)]) {
            t += decide_ticks;
            round.decide_at[static_cast<std::size_t>(r)] = t;
            round.decide_order.push_back(r);
            // What r knew when it decided: nothing reaches it later in the round.
            for (int s = 0; s < n; ++s) {
                round.state_known[b.at(r, s)] = know.state[b.at(r, s)];
                round.action_known[b.at(r, s)] = know.action[b.at(r, s)];
            }
            round.end = std::max(round.end, t);
        }
        if (j + 1 == chain.size()) break;
        const int to = chain[j + 1];
        const int to_rank = know.rank[static_cast<std::size_t>(to)];
        int states = 0, actions = know.decides[static_cast<std::size_t>(r)];
        for (int s = 0; s < n; ++s) {
            if (know.state[b.at(r, s)] && know.rank[static_cast<std::size_t>(s)] < to_rank)
                ++states;
            if (know.action[b.at(r, s)]) ++actions;
        }
        Tick done = t;
        if (b.send(MessageKind::action, r, to, t, states, actions, done))
            know.deliver(round.messages.back());
        t = done;
    }
}

// Phase 2 over the deciders of `order` (rear to front), from `t`: one chain per group of
// req.groups (empty: one chain), side by side; `head` (-1: none) heads the first chain.
void pass_groups(Builder& b, const ChainRequest& req, std::span<const int> order, int head,
                 RoundKnowledge& know, Tick t, std::vector<int>& chain) {
    auto group_of = [&req](int r) {
        return req.groups.empty() ? 0 : req.groups[static_cast<std::size_t>(r)];
    };
    chain.clear();
    int group = -1;  // of the chain under way, -1 before its first decider
    if (head >= 0) {
        chain.push_back(head);
        if (know.decides[static_cast<std::size_t>(head)]) group = group_of(head);
    }
    for (int r : order) {
        if (r == head || !know.decides[static_cast<std::size_t>(r)]) continue;
        const int g = group_of(r);
        if (g != group && group >= 0) {  // group >= 0: the chain holds its decider
            pass_actions(b, chain, know, t, req.decide_ticks);
            chain.clear();
        }
        group = g;
        chain.push_back(r);
    }
    if (!chain.empty()) pass_actions(b, chain, know, t, req.decide_ticks);
}

bool is_absent(const ChainRequest& req, int r) noexcept {
    const auto i = static_cast<std::size_t>(r);
    return i < req.absent.size() && req.absent[i] != 0;
}

// Each robot holds its own state and nothing else (`state_known`, when given, instead),
// written into `k` (its storage reused).
void start_knowledge(const ChainRequest& req, int n, const std::vector<int>& order,
                     std::span<const std::uint8_t> state_known, RoundKnowledge& k) {
    k.robots = n;
    const std::size_t nn = static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
    if (state_known.size() == nn)
        k.state.assign(state_known.begin(), state_known.end());
    else
        k.state.assign(nn, 0);
    for (int r = 0; r < n; ++r) k.state[k.idx(r, r)] = 1;
    k.action.assign(nn, 0);
    // Every robot is ranked; an absent one (not in `order`) after every present one.
    k.rank.assign(static_cast<std::size_t>(n), n);
    for (std::size_t i = 0; i < order.size(); ++i)
        k.rank[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
    k.decides.assign(static_cast<std::size_t>(n), req.deciders.empty() ? 1 : 0);
    for (int r : req.deciders)
        if (r >= 0 && r < n) k.decides[static_cast<std::size_t>(r)] = 1;
    if (!req.absent.empty())
        for (int r = 0; r < n; ++r)
            if (is_absent(req, r)) k.decides[static_cast<std::size_t>(r)] = 0;
}

// The present robots rear to front (position, then id) into `order`.
void present_order(const ChainRequest& req, std::vector<int>& order) {
    rear_to_front(req.positions, order);
    if (!req.absent.empty()) std::erase_if(order, [&req](int r) { return is_absent(req, r); });
}

// No robot expects an absent robot's state: its column of `expected` cleared.
void expect_none_of_absent(const ChainRequest& req, int n, std::vector<std::uint8_t>& expected) {
    if (req.absent.empty()) return;
    for (int s = 0; s < n; ++s) {
        if (!is_absent(req, s)) continue;
        for (int r = 0; r < n; ++r)
            if (r != s)
                expected[static_cast<std::size_t>(r) * static_cast<std::size_t>(n) +
                         static_cast<std::size_t>(s)] = 0;
    }
}

// Scratch of one round on this thread: the rear-to-front order and the action chain.
struct RoundScratch {
    std::vector<int> order, chain;
};
RoundScratch& scratch() {
    thread_local RoundScratch s;
    return s;
}

// The builder's working copy of what robots hold, starting from `start`. Its storage is
// reused from round to round on this thread: a round allocates only its own record.
RoundKnowledge& working_copy(const RoundKnowledge& start) {
    thread_local RoundKnowledge k;
    k = start;
    return k;
}

}  // namespace

void RoundKnowledge::deliver(const MessageHop& m) noexcept {
    const auto n = static_cast<std::size_t>(robots);
    const std::uint8_t* from_state = state.data() + idx(m.src, 0);
    std::uint8_t* to_state = state.data() + idx(m.dst, 0);
    if (m.kind == MessageKind::state) {
        for (std::size_t s = 0; s < n; ++s) to_state[s] |= from_state[s];
        return;
    }
    const int to_rank = rank[static_cast<std::size_t>(m.dst)];
    const std::uint8_t* from_action = action.data() + idx(m.src, 0);
    std::uint8_t* to_action = action.data() + idx(m.dst, 0);
    for (std::size_t s = 0; s < n; ++s) {
        if (from_state[s] && rank[s] < to_rank) to_state[s] = 1;
        to_action[s] |= from_action[s];
    }
    if (decides[static_cast<std::size_t>(m.src)]) to_action[static_cast<std::size_t>(m.src)] = 1;
}

void run_chain_round(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                     ChainRound& round) {
    const int n = static_cast<int>(req.positions.size());
    init_round(round, n, req.start);
    if (n == 0) return;
    round.state_expected.assign(round.state_known.size(), 1);
    expect_none_of_absent(req, n, round.state_expected);
    Builder b{graph, channel, round, n};
    RoundScratch& sc = scratch();
    present_order(req, sc.order);
    const std::vector<int>& order = sc.order;
    start_knowledge(req, n, order, {}, round.before);
    if (order.empty()) return;  // every robot absent: nobody sends or decides
    RoundKnowledge& know = working_copy(round.before);

    // Phase 1: front → rear over the present robots, each forwarding every state it holds.
    Tick t = req.start;
    for (int j = static_cast<int>(order.size()) - 1; j >= 1; --j) {
        const int from = order[static_cast<std::size_t>(j)],
                  to = order[static_cast<std::size_t>(j - 1)];
        int states = 0;
        for (int s = 0; s < n; ++s) states += know.state[b.at(from, s)];
        Tick done = t;
        if (b.send(MessageKind::state, from, to, t, states, 0, done))
            know.deliver(round.messages.back());
        t = done;
    }
    round.aggregation_done = t;
    round.end = t;

    // Phase 2: the rear robot heads the (first group's) chain even when it does not decide
    // (it holds the aggregate); then every decider, rear to front.
    pass_groups(b, req, order, order[0], know, t, sc.chain);
}

ChainRound run_chain_round(const ChainRequest& req, const CommGraph& graph, Channel& channel) {
    ChainRound round;
    run_chain_round(req, graph, channel, round);
    return round;
}

void run_action_passing(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                        std::span<const std::uint8_t> state_known,
                        std::span<const std::uint8_t> state_expected, ChainRound& round) {
    const int n = static_cast<int>(req.positions.size());
    init_round(round, n, req.start);
    if (n == 0) return;
    const std::size_t nn = round.state_known.size();
    if (state_expected.size() == nn)
        round.state_expected.assign(state_expected.begin(), state_expected.end());
    else
        round.state_expected.assign(nn, 1);
    expect_none_of_absent(req, n, round.state_expected);
    Builder b{graph, channel, round, n};
    RoundScratch& sc = scratch();
    present_order(req, sc.order);
    start_knowledge(req, n, sc.order, state_known, round.before);
    RoundKnowledge& know = working_copy(round.before);
    pass_groups(b, req, sc.order, -1, know, req.start, sc.chain);
}

ChainRound run_action_passing(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                              std::vector<std::uint8_t> state_known,
                              std::vector<std::uint8_t> state_expected) {
    ChainRound round;
    run_action_passing(req, graph, channel, state_known, state_expected, round);
    return round;
}

}  // namespace seqalloc::comm
