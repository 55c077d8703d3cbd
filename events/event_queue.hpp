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
#include <cstddef>
#include <cstdint>
#include <vector>

#include "seqalloc/types.hpp"

namespace seqalloc {

// Types and their priorities at one tick: completions and arrivals first, so a decision
// round sees every robot that became free at this tick; message deliveries (the chain
// protocol of §IV-C, Fig. 6) before the round that reads them. A new event type takes a
// priority here and a handler in the simulation; the queue itself does not change.
enum class EventType : std::uint8_t {
    task_complete = 0,
    hop_arrive = 1,
    message_deliver = 2,
    hold_end = 3,
    resume = 4,
    decision_round = 5,
    protocol_timer = 6,
};

constexpr std::uint8_t priority_of(EventType t) noexcept {
    return static_cast<std::uint8_t>(t);
}

struct Event {
    Tick time = 0;
    std::uint64_t order = 0;  // priority << 48 | sequence: ties at one tick, totally ordered
    EventType type = EventType::decision_round;
    std::int32_t robot = -1;
    std::int32_t arg = 0;
};

constexpr bool runs_before(const Event& a, const Event& b) noexcept {
    return a.time < b.time || (a.time == b.time && a.order < b.order);
}

// The pending events are kept sorted, earliest first, in a buffer read from `head_`:
// pop takes the front, push walks back from the end. A new event is usually the latest
// (a hop or a task ends after everything already queued), so it moves past few others,
// and the list holds O(n_r) events (one pending action event per robot, plus rounds and
// messages in flight). Cheaper than a binary heap's sift at these sizes; same order.
class EventQueue {
public:
    void clear() noexcept {
        buf_.clear();
        head_ = 0;
        next_seq_ = 0;
    }
    bool empty() const noexcept { return head_ == buf_.size(); }
    std::size_t size() const noexcept { return buf_.size() - head_; }
    const Event& top() const noexcept { return buf_[head_]; }

    void push(Tick time, EventType type, std::int32_t robot = -1, std::int32_t arg = 0) {
        const Event e{time, (static_cast<std::uint64_t>(priority_of(type)) << 48) | next_seq_++,
                      type, robot, arg};
        if (head_ > 32 && head_ * 2 > buf_.size()) {  // drop the consumed prefix now and then
            buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(head_));
            head_ = 0;
        }
        buf_.push_back(e);
        std::size_t i = buf_.size() - 1;
        while (i > head_ && runs_before(e, buf_[i - 1])) {
            buf_[i] = buf_[i - 1];
            --i;
        }
        buf_[i] = e;
    }

    Event pop() noexcept {
        const Event e = buf_[head_++];
        if (head_ == buf_.size()) {
            buf_.clear();
            head_ = 0;
        }
        return e;
    }

private:
    std::vector<Event> buf_;
    std::size_t head_ = 0;
    std::uint64_t next_seq_ = 0;
};

}  // namespace seqalloc
