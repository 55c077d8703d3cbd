// core/kernel/event_queue.hpp — the future event list, ordered by (time, priority, sequence).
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
#include <span>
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
    // Robot failures (docs/model.md): after everything else at their tick, so a robot that
    // fails at t has done what it would have done at t; several at one tick go in the order
    // they were scheduled (the scripted list's order, then robot id for drawn lifetimes).
    robot_fail = 7,
    robot_repair = 8,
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

// Two layouts, the same order. With few pending events (one action event per robot, plus
// rounds and messages in flight) they are kept sorted, earliest first, in a buffer read
// from `head_`: pop takes the front, push walks back from the end past the few later
// events; at these sizes that beats a heap's sifts. With many (clear(expected) with
// expected > kSortedMax) they form a binary min-heap: push and pop O(log n), so an event
// costs about the same whatever the robot count. Buffers are reused from run to run.
class EventQueue {
public:
    static constexpr std::size_t kSortedMax = 16;

    // Empty the queue; `expected` pending events at a time choose the layout.
    void clear(std::size_t expected = 0) noexcept {
        buf_.clear();
        head_ = 0;
        next_seq_ = 0;
        heap_ = expected > kSortedMax;
    }
    bool empty() const noexcept { return head_ == buf_.size(); }
    std::size_t size() const noexcept { return buf_.size() - head_; }
    const Event& top() const noexcept { return buf_[head_]; }
    // The sequence number the next push gets: events with a lower one were scheduled before.
    std::uint64_t next_sequence() const noexcept { return next_seq_; }
    static constexpr std::uint64_t sequence_of(const Event& e) noexcept {
        return e.order & ((std::uint64_t{1} << 48) - 1);
    }

    void push(Tick time, EventType type, std::int32_t robot = -1, std::int32_t arg = 0) {
        const Event e{time, (static_cast<std::uint64_t>(priority_of(type)) << 48) | next_seq_++,
                      type, robot, arg};
        if (heap_) [[unlikely]]
            heap_push(e);
        else
            sorted_push(e);
    }

    // The pending events, in no particular order (sort them with runs_before): for a caller
    // that compares whole states (core/optimum/optimum.cpp, through Simulation::future_key).
    std::span<const Event> pending() const noexcept {
        return std::span<const Event>(buf_).subspan(head_);
    }

    Event pop() noexcept {
        if (heap_) [[unlikely]]
            return heap_pop();
        return sorted_pop();
    }

private:
    void sorted_push(const Event& e) {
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
    Event sorted_pop() noexcept {
        const Event e = buf_[head_++];
        if (head_ == buf_.size()) {
            buf_.clear();
            head_ = 0;
        }
        return e;
    }

    // Out of line, so the sorted layout's push and pop stay small enough to inline.
    [[gnu::noinline]] void heap_push(const Event& e) {  // head_ stays 0
        buf_.push_back(e);
        std::size_t i = buf_.size() - 1;
        while (i > 0) {  // sift up
            const std::size_t parent = (i - 1) / 2;
            if (!runs_before(e, buf_[parent])) break;
            buf_[i] = buf_[parent];
            i = parent;
        }
        buf_[i] = e;
    }
    [[gnu::noinline]] Event heap_pop() noexcept {
        const Event top = buf_.front();
        const Event last = buf_.back();
        buf_.pop_back();
        const std::size_t n = buf_.size();
        if (n == 0) return top;
        std::size_t i = 0;  // sift the last event down from the root
        for (;;) {
            std::size_t child = 2 * i + 1;
            if (child >= n) break;
            if (child + 1 < n && runs_before(buf_[child + 1], buf_[child])) ++child;
            if (!runs_before(buf_[child], last)) break;
            buf_[i] = buf_[child];
            i = child;
        }
        buf_[i] = last;
        return top;
    }

    std::vector<Event> buf_;
    std::size_t head_ = 0;
    std::uint64_t next_seq_ = 0;
    bool heap_ = false;
};

}  // namespace seqalloc
