// core/world/comm/chain_protocol.hpp — the chain protocols of Fig. 6 and Fig. 3 as message
// schedules: state aggregation front → rear, then sequential action passing rear → front.
//
// Given positions, the communication graph and a Channel (loss, delay, retries), one call
// computes the whole decision round: every hop's send and delivery tick, bytes, tries and
// losses; the tick at which each deciding robot decides; and what it knows then.
//
//   CommGraph g(positions, reach);
//   Channel ch(cfg, n_r, seed, run);
//   ChainRound r = run_chain_round({positions, deciders, now}, g, ch);
//   RoundKnowledge held = r.before;                                // what robots hold at the start
//   for (std::size_t i = 0; i < r.messages.size(); ++i)            // one delivery event per hop
//       queue.push(r.messages[i].deliver, EventType::message_deliver, r.messages[i].hop_to, i);
//   ... at a delivery: if (m.hop_to == m.dst) held.deliver(m);      // relays do not read
//   ... at r.decide_at[d]: d decides on held.knows_state(d, s), held.knows_action(d, s)
//   (the round's own record, r.knows_state(d, s), says the same: it was built by the same rule)
//
// Protocol (docs/protocols.md has the full description):
//  1. Aggregation (Fig. 6) over every robot, ranked rear to front (position, then id):
//     the front robot sends its state to the next one behind; each robot appends its own
//     state and forwards, until the rear robot holds them all. Message j carries every
//     state its sender holds, so sizes grow: header + (states)·state_bytes.
//  2. Action passing (Fig. 3): the chain is the rear robot followed by the deciders, rear
//     to front. The rear robot (deciding first if it is a decider) sends to the next
//     decider; each decider decides on what it has, adds its state and action, and
//     forwards. A message carries the states of robots behind its receiver (the receiver
//     has those ahead from phase 1) and every action of the round so far. Consecutive
//     chain members that are not linked are joined by the fewest-hop route; relays forward
//     without reading.
//  Partitioned rounds (ChainRequest::groups): phase 2 runs one chain per group, side by
//  side from the same tick; the rear robot heads the first group's chain only.
//  Absent robots (ChainRequest::absent, failed ones): both phases rank only the present
//  robots; the graph has no link to an absent robot, so no route runs through it, and two
//  present robots more than k apart with no present robot between them are not linked: a
//  message between them has no route (nothing crosses the gap).
//  A lost message (every try on some hop lost) or an unreachable receiver leaves the
//  receiver with what it had; it proceeds when the sender gives up (max_tries · timeout
//  after the failing hop began — as if told by a reliable abort notice; a simplification).
//  The graph is taken at the round's start: moves that begin during the round do not
//  change its links (rounds last ticks, a hop n_l·1000 ticks).
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "core/world/comm/channel.hpp"
#include "core/world/comm/comm_graph.hpp"

namespace seqalloc::comm {

enum class MessageKind : std::uint8_t { state = 0, action = 1 };

// One hop of one message. A multi-hop message is several records with the same `message`.
struct MessageHop {
    MessageKind kind = MessageKind::state;
    int message = 0;       // index of the logical message in the round
    int src = 0, dst = 0;  // logical endpoints (robot ids)
    int hop_from = 0, hop_to = 0;
    Tick send = 0;     // first try on this hop
    Tick deliver = 0;  // delivery tick; the give-up tick when !delivered
    int bytes = 0;     // of one transmission
    int tries = 0;
    int states = 0;   // states carried
    int actions = 0;  // actions carried
    bool delivered = false;
};

struct RoundCounters {
    std::uint64_t messages = 0;  // logical messages
    std::uint64_t messages_delivered = 0;
    std::uint64_t messages_lost = 0;  // a hop gave up, or no route
    std::uint64_t transmissions = 0;  // every try on every hop (plus ALOHA slots sent)
    std::uint64_t lost_tries = 0;     // tries lost on the link (chain) / receptions lost (ALOHA)
    std::uint64_t collisions = 0;     // ALOHA: receptions destroyed by a collision
    std::uint64_t bytes = 0;          // every try counted

    RoundCounters& operator+=(const RoundCounters& o) noexcept {
        messages += o.messages;
        messages_delivered += o.messages_delivered;
        messages_lost += o.messages_lost;
        transmissions += o.transmissions;
        lost_tries += o.lost_tries;
        collisions += o.collisions;
        bytes += o.bytes;
        return *this;
    }
};

// What every robot holds during one round: fresh states and this round's actions. A
// message that reaches its destination hands over what its sender holds (deliver()); the
// round builder and the kernel's delivery events apply this one rule.
struct RoundKnowledge {
    int robots = 0;
    std::vector<std::uint8_t> state;  // robots × robots: [r·n + s] r holds s's fresh state
    std::vector<std::uint8_t> action;  // robots × robots: [r·n + s] r holds s's action of the round
    std::vector<int> rank;             // per robot id: place in the rear-to-front order
    std::vector<std::uint8_t> decides;  // per robot id: decides this round

    bool knows_state(int r, int s) const noexcept { return state[idx(r, s)] != 0; }
    bool knows_action(int r, int s) const noexcept { return action[idx(r, s)] != 0; }
    // `m` (its last hop) reached m.dst. A state message carries every state its sender
    // holds; an action message the states of robots behind its receiver (it has those
    // ahead from the aggregation), every action its sender holds and, when the sender
    // decides, the sender's own (it is sent after that decision).
    void deliver(const MessageHop& m) noexcept;

    std::size_t idx(int r, int s) const noexcept {
        return static_cast<std::size_t>(r) * static_cast<std::size_t>(robots) +
               static_cast<std::size_t>(s);
    }
};

struct ChainRound {
    int robots = 0;
    Tick start = 0;
    Tick aggregation_done =
        0;         // the rear robot holds its view of the state (-> action phase starts)
    Tick end = 0;  // the last decider has decided
    std::vector<MessageHop> messages;  // in the order they were sent
    std::vector<Tick> decide_at;       // per robot id; -1 for robots that do not decide
    std::vector<int> decide_order;     // deciders, rear to front
    std::vector<std::uint8_t>
        state_known;  // robots × robots: [r·n + s] r had s's fresh state when deciding
    std::vector<std::uint8_t>
        action_known;  // robots × robots: [r·n + s] r had s's action of this round
    // robots × robots: the states r should have had (everyone in chain mode, its
    // neighbourhood in ALOHA mode); a decision missing one of them is stale.
    std::vector<std::uint8_t> state_expected;
    RoundKnowledge
        before;  // what each robot holds before the first message (ALOHA: after the exchange)
    RoundCounters counters;

    Tick latency() const noexcept { return end - start; }
    bool knows_state(int r, int s) const noexcept { return state_known[idx(r, s)] != 0; }
    bool knows_action(int r, int s) const noexcept { return action_known[idx(r, s)] != 0; }
    bool expects_state(int r, int s) const noexcept { return state_expected[idx(r, s)] != 0; }
    // Decisions taken without some expected fresh state, or without some earlier
    // decider's action: the "stale" decisions of docs/protocols.md.
    int stale_decisions() const noexcept;

private:
    std::size_t idx(int r, int s) const noexcept {
        return static_cast<std::size_t>(r) * static_cast<std::size_t>(robots) +
               static_cast<std::size_t>(s);
    }
};

struct ChainRequest {
    std::span<const int> positions;  // per robot id, segments (CommGraph was built from these)
    std::span<const int> deciders;   // robot ids deciding this round, any order; empty = all
    Tick start = 0;
    Tick decide_ticks = 0;  // computing time of one decision (0: the policy is instant)
    // Partitioned rounds (Fig. 14): per robot id the group of each decider, non-decreasing
    // rear to front. Each group passes its actions along its own chain, all groups from the
    // same tick (the round ends with the longest). Empty: one group.
    std::span<const int> groups = {};
    // Robot failures: per robot id, nonzero = absent (failed). An absent robot is not ranked
    // in either phase, sends, receives and relays nothing (build `graph` with the same mask,
    // CommGraph::rebuild), does not decide even when listed in `deciders` (decide_at -1), and
    // no robot expects its state. Empty: every robot present.
    std::span<const std::uint8_t> absent = {};
};

// Phases 1 and 2 above.
ChainRound run_chain_round(const ChainRequest& req, const CommGraph& graph, Channel& channel);
// The same into `round` (its storage reused: no allocation once it has grown).
void run_chain_round(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                     ChainRound& round);

// Phase 2 alone, starting at `start` from a given knowledge matrix (robots × robots,
// [r·n + s] = r holds s's state): the action passing after an ALOHA state exchange.
// The chain starts at the rear-most decider. `state_expected` as in ChainRound (empty =
// every state expected).
ChainRound run_action_passing(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                              std::vector<std::uint8_t> state_known,
                              std::vector<std::uint8_t> state_expected = {});
// The same into `round` (its storage reused).
void run_action_passing(const ChainRequest& req, const CommGraph& graph, Channel& channel,
                        std::span<const std::uint8_t> state_known,
                        std::span<const std::uint8_t> state_expected, ChainRound& round);

}  // namespace seqalloc::comm
