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
    std::uint64_t seq = 0;
    std::uint8_t priority = 0;
    EventType type = EventType::decision_round;
    std::int32_t robot = -1;
    std::int32_t arg = 0;
};

constexpr bool runs_before(const Event& a, const Event& b) noexcept {
    if (a.time != b.time) return a.time < b.time;
    if (a.priority != b.priority) return a.priority < b.priority;
    return a.seq < b.seq;
}

class EventQueue {
public:
    void clear() noexcept {
        heap_.clear();
        next_seq_ = 0;
    }
    bool empty() const noexcept { return heap_.empty(); }
    std::size_t size() const noexcept { return heap_.size(); }
    const Event& top() const noexcept { return heap_.front(); }

    void push(Tick time, EventType type, std::int32_t robot = -1, std::int32_t arg = 0) {
        heap_.push_back(Event{time, next_seq_++, priority_of(type), type, robot, arg});
        std::push_heap(heap_.begin(), heap_.end(), later);
    }

    Event pop() {
        std::pop_heap(heap_.begin(), heap_.end(), later);
        Event e = heap_.back();
        heap_.pop_back();
        return e;
    }

private:
    static bool later(const Event& a, const Event& b) noexcept { return runs_before(b, a); }
    std::vector<Event> heap_;
    std::uint64_t next_seq_ = 0;
};

}  // namespace seqalloc
