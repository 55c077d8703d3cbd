// events/event_queue.hpp — the future event list, ordered by (time, priority, sequence).
//
// The order is total: two events at the same tick are ordered by the priority of their
// type, then by the order they were scheduled in. Nothing depends on heap internals,
// so a run is deterministic (as in OMNeT++ and ns-3).
//
//   EventQueue q;
//   q.push(t, EventType::hop_arrive, robot);
//   while (!q.empty()) { Event e = q.pop(); ... }
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "seqalloc/types.hpp"

namespace seqalloc {

// Types and their priorities at one tick: completions and arrivals first, so a decision
// round sees every robot that became free at this tick. New event types (message send
// and delivery, issue 5) take a priority here and a handler in the simulation; the
// queue itself does not change.
enum class EventType : std::uint8_t {
    task_complete = 0,
    hop_arrive = 1,
    message_deliver = 2,
    hold_end = 3,
    resume = 4,
    decision_round = 5,
    protocol_timer = 6,
};

constexpr std::uint8_t priority_of(EventType t) noexcept { return static_cast<std::uint8_t>(t); }

struct Event {
    Tick time = 0;
    std::uint64_t order = 0;  // priority << 48 | sequence: ties at one tick, totally ordered
    EventType type = EventType::decision_round;
    std::int32_t robot = -1;
    std::int32_t arg = 0;

    std::uint8_t priority() const noexcept { return static_cast<std::uint8_t>(order >> 48); }
    std::uint64_t seq() const noexcept { return order & ((1ULL << 48) - 1); }
};

constexpr bool runs_before(const Event& a, const Event& b) noexcept {
    return a.time < b.time || (a.time == b.time && a.order < b.order);
}

// The pending events are kept sorted, latest first, so the next event is popped from
// the back. The list holds O(n_r) events (each robot has at most one pending action
// event, plus rounds and messages in flight), where a sorted insert by binary search
// and a short memmove beats a binary heap's sift-down; both give the same order.
class EventQueue {
public:
    void clear() noexcept {
        pending_.clear();
        next_seq_ = 0;
    }
    bool empty() const noexcept { return pending_.empty(); }
    std::size_t size() const noexcept { return pending_.size(); }
    const Event& top() const noexcept { return pending_.back(); }

    void push(Tick time, EventType type, std::int32_t robot = -1, std::int32_t arg = 0) {
        const Event e{time, (static_cast<std::uint64_t>(priority_of(type)) << 48) | next_seq_++, type, robot, arg};
        // First position whose event runs before e: e goes just before it (latest first).
        auto it = std::upper_bound(pending_.begin(), pending_.end(), e,
                                   [](const Event& x, const Event& y) { return runs_before(y, x); });
        pending_.insert(it, e);
    }

    Event pop() {
        const Event e = pending_.back();
        pending_.pop_back();
        return e;
    }

private:
    std::vector<Event> pending_;
    std::uint64_t next_seq_ = 0;
};

}  // namespace seqalloc
