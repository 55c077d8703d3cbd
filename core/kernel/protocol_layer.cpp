// core/kernel/protocol_layer.cpp — decision rounds whose information travels as messages
// (docs/protocols.md). The message schedule of a round comes from the comm library
// (core/world/comm/): who sends what to whom, when each hop is delivered or given up, and
// when each robot decides. Here it becomes events: a message_deliver event hands its
// message to the receiver, and at its protocol_timer a robot decides on an Observation
// built from what has been delivered to it.
//
// Robot failures (docs/protocols.md, "Robot failures"): a robot failed when a round starts is
// absent from it (the comm library ranks, links and expects only the present robots); one that
// fails or is repaired during a round takes no further part in it: a hop from or to it is lost
// from then on, and it does not decide in it (a repaired robot decides in the next round).
#include <algorithm>
#include <cmath>
#include <span>
#include <utility>
#include <vector>

#include "core/base/streams.hpp"
#include "core/kernel/decision_rounds.hpp"
#include "core/world/comm/aloha.hpp"
#include "core/world/comm/chain_protocol.hpp"
#include "core/world/comm/channel.hpp"
#include "core/world/comm/comm_graph.hpp"

namespace seqalloc {

namespace {

class ProtocolRounds final : public DecisionRounds {
public:
    ProtocolRounds(const comm::CommConfig& c, RoundKernel k, std::uint64_t seed, std::uint64_t run,
                   Policy* estimator)
        : cfg_(c),
          channel_(c, k.info().robots, seed, run),
          access_(stream(seed, run, Purpose::medium_access)),
          estimator_(estimator) {
        const auto n = k.robots().size();
        // Everyone starts knowing the start: every robot at segment 0, every task free.
        known_robots_.assign(n, std::vector<RobotView>(k.robots().begin(), k.robots().end()));
        known_tasks_.assign(n, std::vector<TaskView>(k.tasks().begin(), k.tasks().end()));
        done_prefix_.assign(n, 1);
        in_round_.assign(n, 0);
        decided_view_.assign(n, RobotView{});
        round_action_of_.assign(n, -1);
    }

    std::unique_ptr<DecisionRounds> clone() const override {
        auto copy = std::make_unique<ProtocolRounds>(*this);
        // Copied during a decision (a lookahead policy): the copy's knowledge without the
        // decision's marks, as if copied between decisions.
        if (marked_ >= 0) {
            auto& tasks = copy->known_tasks_[static_cast<std::size_t>(marked_)];
            for (auto it = undo_.rbegin(); it != undo_.rend(); ++it)
                tasks[static_cast<std::size_t>(it->first)] = it->second;
            copy->undo_.clear();
            copy->marked_ = -1;
        }
        copy->obs_tasks_ = {};
        // A decision prepared for a stepping caller is not copied (its view points into this
        // object's knowledge): the copy has none pending.
        copy->obs_ = Observation{};
        copy->pending_robot_ = -1;
        return copy;
    }
    void start_round(RoundKernel k, Policy& policy, EventObserver* observer) override;
    void on_message(RoundKernel k, const Event& e) override;
    void on_timer(RoundKernel k, Policy& policy, EventObserver* observer) override;
    void finish(CommStats& stats) const override;
    void set_partition(const Partition& p) override { asked_ = p; }

    void set_stepping(bool on) noexcept override { stepping_ = on; }
    bool find_pending(RoundKernel k) override;
    bool pending() const noexcept override { return pending_robot_ >= 0; }
    int pending_robot() const noexcept override { return pending_robot_; }
    const Observation& observation() const noexcept override { return obs_; }
    void decide_pending(RoundKernel k, Policy& policy, EventObserver* observer) override;

private:
    void draw_groups(RoundKernel k);
    void schedule_round_events(RoundKernel k);
    void prepare_decision(RoundKernel k, int d, Policy& policy);  // obs_ of decider d
    void finish_decision(RoundKernel k, int d, Policy& policy, EventObserver* observer);
    bool take_states(RoundKernel k, int d);
    bool take_actions(RoundKernel k, int d, const Observation& base, Policy& policy);
    void mark_assigned(int seg, int holder) {
        TaskView& t = obs_tasks_[static_cast<std::size_t>(seg)];
        undo_.emplace_back(seg, t);
        t.status = TaskStatus::assigned;
        t.holder = holder;
    }
    void estimate_action(RoundKernel k, int s, const Observation& base, Policy& policy);
    bool mark_absent(RoundKernel k);
    bool lost_to_failure(RoundKernel k, const Event& e);

    comm::CommConfig cfg_;
    comm::Channel channel_;
    comm::CommGraph graph_;  // rebuilt each round; kept when the links did not change
    Rng access_;
    Policy* estimator_;          // second policy instance for missing actions (may be null)
    Tick busy_until_ = -1;       // end of the round under way
    int pending_ = 0;            // deciders of that round that have not decided yet
    comm::ChainRound round_;     // the round's schedule
    comm::AlohaRound aloha_;     // ALOHA mode: the exchange's storage, reused
    comm::RoundKnowledge held_;  // what each robot holds so far in the round (delivered messages)
    std::vector<int> deciders_;
    std::vector<Action> actions_;         // the round's actions, in decision order
    std::vector<RobotView> snap_robots_;  // the world when the round started (what states carry)
    std::vector<TaskView> snap_tasks_;
    // Robot failures (only with RunSetup::failures): per robot id, failed when the round
    // started; the kernel's stamp() then (who failed or was repaired since); per message of
    // the round, lost to a failure during it.
    std::vector<std::uint8_t> absent_;
    std::uint64_t round_stamp_ = 0;
    std::vector<std::uint8_t> broken_;
    std::vector<std::vector<RobotView>>
        known_robots_;  // per robot: last state received of each robot
    std::vector<std::vector<TaskView>> known_tasks_;  // per robot: last task status it received
    // Per robot: segments 1 .. done_prefix_ - 1 are done in its known_tasks_ (done is final).
    std::vector<int> done_prefix_;
    std::vector<std::uint8_t> in_round_;
    std::vector<RobotView>
        decided_view_;  // a decider right after its decision (what its action message says)
    std::vector<int> round_action_of_;  // index into actions_ per robot, -1 before deciding
    std::vector<Tick> timer_ticks_;     // scratch: the round's distinct decision ticks
    std::vector<double> latencies_;
    std::vector<RobotView> obs_robots_;
    // The decider's Observation reads its known_tasks_ in place; the round's assignments it
    // learns (or estimates) are marked there for the decision and undone after it.
    std::span<TaskView> obs_tasks_;
    std::vector<std::pair<int, TaskView>> undo_;  // segment, view before the mark
    int marked_ = -1;                             // the robot deciding on them, -1 when none
    std::vector<Action> obs_earlier_;
    ActionList guesses_;
    // Partitioned rounds: per robot id its group this round (-1: not deciding) and role.
    Partition partition_;             // the round's (its stream goes on from round to round)
    std::optional<Partition> asked_;  // set_partition: applies from the next round on
    std::vector<int> group_of_;
    std::vector<std::uint8_t> maintain_of_;
    std::vector<int> rear_first_;   // scratch: the round's deciders, rear first
    std::vector<int> drawn_group_;  // scratch of Partition::draw
    std::vector<std::uint8_t> drawn_role_;
    // The decisions of the protocol_timer under way: the next index into round_.decide_order,
    // the robot whose decision is prepared in obs_ (-1: none), the policy that estimates.
    std::size_t timer_next_ = 0;
    int pending_robot_ = -1;
    Policy* timer_policy_ = nullptr;
    bool stepping_ = false;
    Observation obs_;
};

// Each decider's group and role (Partition::draw over the deciders, rear first by committed
// position then id, the order of the comm library's chains).
void ProtocolRounds::draw_groups(RoundKernel k) {
    const std::span<const int> committed = k.committed();
    rear_first_.assign(deciders_.begin(), deciders_.end());
    comm::sort_rear_to_front(rear_first_,
                             [committed](int r) { return committed[static_cast<std::size_t>(r)]; });
    partition_.draw(rear_first_.size(), drawn_group_, drawn_role_);
    group_of_.assign(k.robots().size(), -1);
    maintain_of_.assign(k.robots().size(), 0);
    for (std::size_t i = 0; i < rear_first_.size(); ++i) {
        group_of_[static_cast<std::size_t>(rear_first_[i])] = drawn_group_[i];
        maintain_of_[static_cast<std::size_t>(rear_first_[i])] = drawn_role_[i];
    }
}

void ProtocolRounds::start_round(RoundKernel k, Policy&, EventObserver*) {
    if (asked_) partition_ = *std::exchange(asked_, std::nullopt);
    const Tick now = k.now();
    deciders_.clear();
    for (const RobotView& rv : k.robots())
        if (rv.activity == Activity::deciding && !in_round_[static_cast<std::size_t>(rv.id)])
            deciders_.push_back(rv.id);
    if (deciders_.empty()) return;
    k.count_round();
    ++k.comm().rounds;
    // Failed robots are out of the round: no links, no rank, no state expected of them.
    const std::span<const std::uint8_t> absent = k.failures_on() && mark_absent(k)
                                                     ? std::span<const std::uint8_t>(absent_)
                                                     : std::span<const std::uint8_t>{};
    graph_.rebuild(k.committed(), k.info().reach, absent);
    comm::ChainRequest req{k.committed(), deciders_, now, 0};
    req.absent = absent;
    if (partition_.on) {
        draw_groups(k);
        req.groups = group_of_;
    }
    // Into the storage of the rounds before (no allocation once it has grown).
    if (cfg_.mode == comm::CommMode::chain) {
        comm::run_chain_round(req, graph_, channel_, round_);
    } else {
        comm::run_aloha_round(req, graph_, channel_, access_, aloha_);
        std::swap(round_, aloha_.round);
    }
    held_ = round_.before;  // each robot's own state (ALOHA: what the exchange brought)
    snap_robots_.assign(k.robots().begin(), k.robots().end());
    snap_tasks_.assign(k.tasks().begin(), k.tasks().end());
    std::fill(round_action_of_.begin(), round_action_of_.end(), -1);
    actions_.clear();
    if (k.failures_on()) {
        round_stamp_ = k.stamp();
        broken_.assign(round_.messages.size(), 0);  // by message id (< the hop records)
    }
    schedule_round_events(k);
    auto& c = k.comm();
    c.messages += round_.counters.messages;
    c.messages_delivered += round_.counters.messages_delivered;
    c.messages_lost += round_.counters.messages_lost;
    c.transmissions += round_.counters.transmissions;
    c.collisions += round_.counters.collisions;
    c.bytes += round_.counters.bytes;
    latencies_.push_back(to_steps(round_.latency()));
}

// One delivery event per delivered hop; one timer per distinct decision tick (deciders
// sharing a tick decide in one go, in chain order, as one ideal round would).
void ProtocolRounds::schedule_round_events(RoundKernel k) {
    const Tick now = k.now();
    for (std::size_t i = 0; i < round_.messages.size(); ++i) {
        const auto& m = round_.messages[i];
        if (m.delivered)
            k.schedule(std::max(now, m.deliver), EventType::message_deliver, m.hop_to,
                       static_cast<int>(i));
    }
    timer_ticks_.clear();
    for (int d : deciders_) {
        in_round_[static_cast<std::size_t>(d)] = 1;
        ++pending_;
        timer_ticks_.push_back(std::max(now, round_.decide_at[static_cast<std::size_t>(d)]));
    }
    std::sort(timer_ticks_.begin(), timer_ticks_.end());
    timer_ticks_.erase(std::unique(timer_ticks_.begin(), timer_ticks_.end()), timer_ticks_.end());
    for (Tick t : timer_ticks_) k.schedule(t, EventType::protocol_timer);
    busy_until_ = std::max(now, round_.end);
    // Robots freed meanwhile wait for the next round, one tick after this one's last decision.
    k.hold_rounds_until(pending_ > 0 ? busy_until_ + 1 : 0);
}

void ProtocolRounds::on_message(RoundKernel k, const Event& e) {
    // Deliveries come in the order they were sent and before any decision at their tick
    // (event priorities), so a message hands over what its sender held when it sent it.
    const comm::MessageHop& m = round_.messages[static_cast<std::size_t>(e.arg)];
    if (k.failures_on() && lost_to_failure(k, e)) return;
    if (m.hop_to == m.dst) held_.deliver(m);  // relays forward without reading
}

// Per robot id: failed now (absent from the round about to start). Whether any is.
bool ProtocolRounds::mark_absent(RoundKernel k) {
    absent_.assign(k.robots().size(), 0);
    bool any = false;
    for (const RobotView& rv : k.robots())
        if (rv.activity == Activity::failed) {
            absent_[static_cast<std::size_t>(rv.id)] = 1;
            any = true;
        }
    return any;
}

// A hop whose sender or receiver failed (or was repaired) since the round began does not
// arrive, nor do the later hops of its message: the message is lost (a transmission under
// way when its sender fails is not completed). The schedule counted it delivered: recounted.
bool ProtocolRounds::lost_to_failure(RoundKernel k, const Event& e) {
    const auto i = static_cast<std::size_t>(e.arg);
    const comm::MessageHop& m = round_.messages[i];
    std::uint8_t& broken = broken_[static_cast<std::size_t>(m.message)];
    if (broken) return true;
    if (!k.changed_since(m.hop_from, round_stamp_) && !k.changed_since(m.hop_to, round_stamp_))
        return false;
    broken = 1;
    std::size_t last = i;  // a message's hops are consecutive records
    while (last + 1 < round_.messages.size() && round_.messages[last + 1].message == m.message)
        ++last;
    if (round_.messages[last].delivered && round_.messages[last].hop_to == m.dst) {
        --k.comm().messages_delivered;
        ++k.comm().messages_lost;
    }
    return true;
}

void ProtocolRounds::on_timer(RoundKernel k, Policy& policy, EventObserver* observer) {
    timer_next_ = 0;
    timer_policy_ = &policy;
    if (stepping_) {
        if (find_pending(k)) k.pause();
        return;
    }
    while (find_pending(k)) decide_pending(k, policy, observer);
}

// The next robot of round_.decide_order whose decision falls on this tick.
bool ProtocolRounds::find_pending(RoundKernel k) {
    const Tick now = k.now();
    pending_robot_ = -1;
    for (; timer_next_ < round_.decide_order.size(); ++timer_next_) {
        const int d = round_.decide_order[timer_next_];
        const auto di = static_cast<std::size_t>(d);
        if (!in_round_[di] || std::max(now, round_.decide_at[di]) != now) continue;
        in_round_[di] = 0;
        if (--pending_ == 0) k.hold_rounds_until(0);
        if (k.robots()[di].activity != Activity::deciding) continue;
        // Failed since the round began (and repaired: deciding again): it decides in the next.
        if (k.changed_since(d, round_stamp_)) continue;
        prepare_decision(k, d, *timer_policy_);
        pending_robot_ = d;
        return true;
    }
    return false;
}

void ProtocolRounds::decide_pending(RoundKernel k, Policy& policy, EventObserver* observer) {
    const int d = pending_robot_;
    pending_robot_ = -1;
    ++timer_next_;
    finish_decision(k, d, policy, observer);
}

// Robot d decides on what has been delivered to it: fresh states where they arrived,
// stale ones where not, and the actions of earlier deciders whose messages reached it.
// Missing actions are estimated by the estimator (else `policy`).
void ProtocolRounds::prepare_decision(RoundKernel k, int d, Policy& policy) {
    const auto di = static_cast<std::size_t>(d);
    obs_.scenario = &k.info();
    obs_.now = k.now();
    bool stale = take_states(k, d);
    obs_robots_ = known_robots_[di];
    obs_robots_[di] = k.robots()[di];
    obs_tasks_ = known_tasks_[di];
    undo_.clear();
    marked_ = d;
    stale = take_actions(k, d, obs_, policy) || stale;
    obs_.robots = obs_robots_;
    obs_.tasks = obs_tasks_;
    obs_.self = d;
    obs_.earlier = obs_earlier_;
    obs_.round_index = static_cast<int>(obs_earlier_.size());
    obs_.group = partition_.on ? group_of_[di] : -1;
    obs_.maintain = partition_.on && maintain_of_[di] != 0;
    k.comm().stale_decisions += stale ? 1 : 0;
    k.comm().protocol_wait_steps += to_steps(k.now() - k.robots()[di].since);
}

void ProtocolRounds::finish_decision(RoundKernel k, int d, Policy& policy,
                                     EventObserver* observer) {
    const auto di = static_cast<std::size_t>(d);
    round_action_of_[di] = static_cast<int>(actions_.size());
    actions_.push_back(k.decide(d, obs_, policy, observer));
    decided_view_[di] = k.robots()[di];
    // What d knows stays what was delivered to it: the marks were for this decision only.
    for (auto it = undo_.rbegin(); it != undo_.rend(); ++it)
        obs_tasks_[static_cast<std::size_t>(it->first)] = it->second;
    undo_.clear();
    marked_ = -1;
}

// The states delivered to d this round replace what it knew of their senders. Returns
// whether some state d should have received is missing.
bool ProtocolRounds::take_states(RoundKernel k, int d) {
    const auto di = static_cast<std::size_t>(d);
    const int n = static_cast<int>(k.robots().size());
    const int reach = k.info().reach, segments = k.info().segments;
    auto& known_r = known_robots_[di];
    auto& known_t = known_tasks_[di];
    // A state message carries the sender's task window [pos - k, pos + 2k] (Fig. 7); every
    // task behind the rear-most known robot is done. (Every window copies from the same
    // snapshot, so their order does not matter.)
    auto copy_window = [&](int pos) {
        const int lo = std::max(1, pos - reach), hi = std::min(segments, pos + 2 * reach);
        for (int seg = lo; seg <= hi; ++seg)
            known_t[static_cast<std::size_t>(seg)] = snap_tasks_[static_cast<std::size_t>(seg)];
    };
    copy_window(snap_robots_[di].position);
    int lowest_known = k.robots()[di].position;
    bool stale = false;
    for (int s = 0; s < n; ++s) {
        const auto si = static_cast<std::size_t>(s);
        if (s == d) continue;
        if (held_.knows_state(d, s)) {
            known_r[si] = snap_robots_[si];
            lowest_known = std::min(lowest_known, snap_robots_[si].position);
            copy_window(snap_robots_[si].position);
        } else if (round_.expects_state(d, s)) {
            stale = true;
        }
    }
    // A done task never changes, so the done prefix d already holds is not copied again.
    int& prefix = done_prefix_[di];
    bool done_so_far = true;
    for (int seg = prefix; seg < std::min(lowest_known, segments + 1); ++seg) {
        const TaskView& t = snap_tasks_[static_cast<std::size_t>(seg)];
        known_t[static_cast<std::size_t>(seg)] = t;
        done_so_far = done_so_far && t.status == TaskStatus::done;
        if (done_so_far) prefix = seg + 1;
    }
    return stale;
}

// The earlier deciders' actions: those delivered to d enter its Observation (and what it
// knows of their senders); the missing ones are estimated. Returns whether one was missing.
bool ProtocolRounds::take_actions(RoundKernel k, int d, const Observation& base, Policy& policy) {
    auto& known_r = known_robots_[static_cast<std::size_t>(d)];
    bool stale = false;
    obs_earlier_.clear();
    for (int s : round_.decide_order) {
        const auto si = static_cast<std::size_t>(s);
        if (round_action_of_[si] < 0) continue;  // not decided yet
        if (partition_.on && !held_.knows_action(d, s) &&
            group_of_[si] != group_of_[static_cast<std::size_t>(d)]) {
            // Another group's robot, deciding at the same time: unknown to d, unless it is
            // an earlier group's maintaining robot (the base policy, which d can compute).
            if (group_of_[si] < group_of_[static_cast<std::size_t>(d)] && maintain_of_[si])
                estimate_action(k, s, base, policy);
            continue;
        }
        if (!held_.knows_action(d, s)) {
            // A robot d knows to have failed takes no action: nothing to estimate. (Failed
            // robots send nothing, so d's view of one is its last state, alive, and the
            // robot is estimated as any other: docs/protocols.md, "Robot failures".)
            if (obs_robots_[si].activity == Activity::failed) continue;
            // The action did not arrive: estimate it with the policy itself, from what d
            // knows (§IV-B: robot i estimates the others' actions with the base policy).
            stale = true;
            estimate_action(k, s, base, policy);
            continue;
        }
        obs_robots_[si] = decided_view_[si];
        known_r[si] = decided_view_[si];
        const int seg = decided_view_[si].task_segment;
        if (seg >= 0) {
            mark_assigned(seg, s);
        }
        obs_earlier_.push_back(actions_[static_cast<std::size_t>(round_action_of_[si])]);
    }
    return stale;
}

void ProtocolRounds::estimate_action(RoundKernel k, int s, const Observation& base,
                                     Policy& policy) {
    const auto si = static_cast<std::size_t>(s);
    if (obs_robots_[si].activity == Activity::failed) return;  // known failed: no action
    Observation est = base;
    est.robots = obs_robots_;
    est.tasks = obs_tasks_;
    est.self = s;
    est.earlier = {};
    est.round_index = 0;
    est.group = partition_.on ? group_of_[si] : -1;
    est.maintain = partition_.on && maintain_of_[si] != 0;
    RobotView& view = obs_robots_[si];
    view.activity = Activity::deciding;  // as d last knew it, about to decide
    view.action_target = view.position;
    guesses_.clear();
    (estimator_ ? *estimator_ : policy).rank(est, guesses_);
    for (const Action& a : guesses_) {
        if (k.local_rejection(view.position, a, obs_tasks_) != Rejection::none) continue;
        const int target = view.position + a.forward;
        view.action_target = target;
        if (a.take_task) {
            view.task_segment = target;
            mark_assigned(target, s);
        }
        break;
    }
    ++k.comm().estimated_actions;
}

void ProtocolRounds::finish(CommStats& stats) const {
    if (latencies_.empty()) return;
    double sum = 0;
    for (double l : latencies_) sum += l;
    stats.latency_mean_steps = sum / static_cast<double>(latencies_.size());
    std::vector<double> sorted = latencies_;
    std::sort(sorted.begin(), sorted.end());
    // Nearest-rank p95.
    const auto rank =
        static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(sorted.size())));
    stats.latency_p95_steps = sorted[std::max<std::size_t>(rank, 1) - 1];
}

}  // namespace

std::unique_ptr<DecisionRounds> protocol_rounds(const comm::CommConfig& config, RoundKernel k,
                                                std::uint64_t seed, std::uint64_t run,
                                                Policy* estimator) {
    return std::make_unique<ProtocolRounds>(config, k, seed, run, estimator);
}

}  // namespace seqalloc
