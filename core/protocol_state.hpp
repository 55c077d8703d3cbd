// core/protocol_state.hpp — the state of the protocol layer of one run (internal).
#pragma once
#include <vector>

#include "core/simulation.hpp"
#include "events/comm/chain_protocol.hpp"
#include "events/comm/channel.hpp"
#include "events/streams.hpp"

namespace seqalloc {

struct ProtocolState {
    ProtocolState(const comm::CommConfig& c, int robots, std::uint64_t seed, std::uint64_t run)
        : cfg(c), channel(c, robots, seed, run), access(stream(seed, run, Purpose::medium_access)) {}

    comm::CommConfig cfg;
    comm::Channel channel;
    Rng access;
    Tick busy_until = -1;            // end of the round under way
    int pending = 0;                 // deciders of that round that have not decided yet
    Policy* estimator = nullptr;     // second policy instance for missing actions (may be null)
    comm::ChainRound round;
    std::vector<RobotView> snap_robots;   // the world when the round started (what states carry)
    std::vector<TaskView> snap_tasks;
    std::vector<std::vector<RobotView>> known_robots;  // per robot: last state received of each robot
    std::vector<std::vector<TaskView>> known_tasks;    // per robot: last task status it received
    std::vector<std::uint8_t> in_round;
    std::vector<RobotView> decided_view;  // a decider right after its decision (what its action message says)
    std::vector<int> round_action_of;     // index into round actions per robot, -1 before deciding
    std::vector<Tick> timer_ticks;        // scratch: the round's distinct decision ticks
    std::vector<double> latencies;
    std::vector<RobotView> obs_robots;
    std::vector<TaskView> obs_tasks;
    std::vector<Action> obs_earlier;
};

}  // namespace seqalloc
