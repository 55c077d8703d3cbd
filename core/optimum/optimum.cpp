// core/optimum/optimum.cpp — depth-first branch and bound over copies of the Simulation.
#include "core/optimum/optimum.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/base/key_table.hpp"
#include "core/kernel/decision_rounds.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/kernel/next_decision.hpp"
#include "core/optimum/scripted_policy.hpp"
#include "core/runtime/given_policy.hpp"
#include "core/runtime/host_impl.hpp"
#include "core/runtime/run_setup.hpp"

namespace seqalloc {

namespace {

constexpr Tick kNever = std::numeric_limits<Tick>::max();

Tick ceil_to_step(Tick t) {
    return (t + kTicksPerStep - 1) / kTicksPerStep * kTicksPerStep;
}

// The transposition table: 128-bit hashes of future keys and the earliest time each was
// expanded at. Open addressing, linear probing; it doubles when half full up to `max_slots`,
// then inserts stop when it is 3/4 full (lookups go on).
class Table {
public:
    explicit Table(std::size_t max_slots)
        : max_slots_(std::bit_ceil(std::max<std::size_t>(max_slots, 1024))) {}
    // True when the state should be expanded now (unseen, or seen only later); records `now`.
    bool admit(std::uint64_t h1, std::uint64_t h2, Tick now, std::uint64_t& hits) {
        if (e_.empty()) e_.resize(1024);
        h2 |= 1;  // 0 marks an empty slot
        Entry* e = find(h1, h2);
        if (e->h2 == 0) {
            if (used_ * 2 >= e_.size() && e_.size() < max_slots_) {
                grow();
                e = find(h1, h2);
            }
            if (used_ * 4 < e_.size() * 3) {
                *e = {h1, h2, now};
                ++used_;
            }
            return true;
        }
        if (e->t <= now) {
            ++hits;
            return false;
        }
        e->t = now;
        return true;
    }

private:
    struct Entry {
        std::uint64_t h1 = 0, h2 = 0;
        Tick t = 0;
    };
    // The slot holding (h1, h2), or the empty slot where it would go.
    Entry* find(std::uint64_t h1, std::uint64_t h2) {
        const std::size_t mask = e_.size() - 1;
        for (std::size_t i = h1 & mask;; i = (i + 1) & mask)
            if (e_[i].h2 == 0 || (e_[i].h1 == h1 && e_[i].h2 == h2)) return &e_[i];
    }
    void grow() {
        std::vector<Entry> old(e_.size() * 2);
        old.swap(e_);
        for (const Entry& x : old)
            if (x.h2 != 0) *find(x.h1, x.h2) = x;
    }
    std::size_t max_slots_;
    std::size_t used_ = 0;
    std::vector<Entry> e_;
};

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {
    h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h *= 0xbf58476d1ce4e5b9ULL;
    return h ^ (h >> 31);
}

struct Child {
    Simulation sim;
    Tick est = 0;
    int rank = 0;  // the first dive's preference: tasks nearest first, then moves, hold last
    Decision d;
};

// The children of one DFS level. Their Simulations stay allocated from node to node (a copy
// assigned into one reuses its buffers), so a node costs few allocations.
struct Frame {
    std::vector<Child> kids;         // kids[0, count) are this node's
    std::vector<std::size_t> order;  // by estimate, then rank
    std::size_t count = 0;
    std::size_t next = 0;  // order[next] is under way
};

class Search {
public:
    Search(const ScenarioInfo& info, const OptimumOptions& opt)
        : info_(info),
          opt_(opt),
          table_(opt.table_slots),
          // one Simulation copy, generously (measured about half this): tasks, robots, events
          sim_bytes_(static_cast<std::size_t>(info.segments + 1) * 48 +
                     static_cast<std::size_t>(info.robots) * 256 + 4096) {}
    OptimumResult run(Simulation root, double instance_bound);

private:
    Tick estimate(const Simulation& s) const;
    void expand(const Simulation& root, Tick est);
    void make_children(const Simulation& s, Frame& out);
    bool admit(const Simulation& s);
    bool out_of_time();
    Tick frontier_bound() const;

    ScenarioInfo info_;
    const OptimumOptions& opt_;
    Table table_;
    // The DFS levels (a deque: a level stays put while deeper levels are added).
    std::deque<Frame> frames_;
    Schedule path_, best_;
    Tick incumbent_ = kNever;
    Tick stop_est_ = kNever;  // estimate of the node the time limit stopped at
    std::uint64_t nodes_ = 0, hits_ = 0;
    bool stop_ = false, memory_stop_ = false;
    std::size_t kid_slots_ = 0;  // Simulations held by frames_
    std::size_t sim_bytes_ = 0;  // about what one of them holds
    std::chrono::steady_clock::time_point start_;
    double last_progress_ = 0;
    Tick root_est_ = 0;
    mutable std::vector<std::pair<int, Tick>> scratch_;
    mutable std::vector<Tick> suffix_;
    Tick root_ib_ = 0;  // instance_bound of the loads, a bound on every schedule
    std::vector<std::int64_t> key_;
};

// How long robot `rv` is still busy with its current action: until it stands free at the
// action's end, its task (if any) done.
Tick busy_for(const Simulation& s, const RobotView& rv) {
    const Tick now = s.now();
    const Tick hop = static_cast<Tick>(s.info().move_steps) * kTicksPerStep;
    const Tick held =
        rv.task_segment > 0
            ? static_cast<Tick>(s.field().load[static_cast<std::size_t>(rv.task_segment)]) *
                  kTicksPerStep
            : 0;
    switch (rv.activity) {
        case Activity::moving:
            return std::max<Tick>(0, rv.since + hop - now) +
                   (rv.action_target - rv.hop_target) * hop + held;
        case Activity::paused:
            return (rv.action_target - rv.position) * hop + held;
        case Activity::working:
            return std::max<Tick>(0, rv.work_started + held - now);
        case Activity::holding:
            return std::max<Tick>(0, rv.since + kTicksPerStep - now);
        default:
            return 0;
    }
}

// Admissible (docs/optimum.md): never above the best completion reachable from `s`.
Tick Search::estimate(const Simulation& s) const {
    const Tick hop = static_cast<Tick>(info_.move_steps) * kTicksPerStep;
    const int n = info_.segments;
    const Tick span = static_cast<Tick>(info_.robots - 1) * info_.reach;  // the chain's longest
    auto load = [&s](int seg) {
        return static_cast<Tick>(s.field().load[static_cast<std::size_t>(seg)]) * kTicksPerStep;
    };
    // suffix_[j]: the largest free load at segments >= j (0 when none).
    suffix_.assign(static_cast<std::size_t>(n) + 2, 0);
    for (int j = n; j >= 1; --j)
        suffix_[static_cast<std::size_t>(j)] = std::max(
            suffix_[static_cast<std::size_t>(j) + 1],
            s.tasks()[static_cast<std::size_t>(j)].status == TaskStatus::free ? load(j) : 0);
    Tick best = std::max(s.now(), root_ib_);
    scratch_.clear();
    for (const RobotView& rv : s.robots()) {
        const Tick free_at = s.now() + busy_for(s, rv);
        const Tick c = free_at + (n - rv.action_target) * hop;  // c_r: then walk to n_s
        best = std::max(best, c);
        scratch_.emplace_back(rv.action_target, c);
        // Until free_at nobody commits past action_target + span (the chain); a free task
        // beyond it starts after that and one hop per segment past the limit.
        const Tick beyond = rv.action_target + span + 1;
        if (beyond <= n)
            best = std::max(best, free_at + (n - rv.action_target - span) * hop +
                                      suffix_[static_cast<std::size_t>(beyond)]);
    }
    std::sort(scratch_.begin(), scratch_.end());
    // Free tasks at or behind segment j: only robots whose action ends at or behind j can do
    // them, each after its c_r (less its walk, which it still needs afterwards).
    Tick sum = 0, min_c = kNever, work = 0;
    Tick count = 0;
    std::size_t r = 0;
    for (int j = 0; j <= n; ++j) {
        for (; r < scratch_.size() && scratch_[r].first <= j; ++r) {
            sum += scratch_[r].second;
            min_c = std::min(min_c, scratch_[r].second);
            ++count;
        }
        if (j == 0 || s.tasks()[static_cast<std::size_t>(j)].status != TaskStatus::free) continue;
        if (count == 0) return kNever;  // nobody can do task j: no completion below
        work += load(j);
        best = std::max(best, min_c + load(j));
        const Tick per = (sum + work + count * kTicksPerStep - 1) / (count * kTicksPerStep);
        best = std::max(best, per * kTicksPerStep);
    }
    return ceil_to_step(best);
}

void Search::make_children(const Simulation& s, Frame& out) {
    out.count = 0;
    const int r = s.rounds().pending_robot();
    const int k = info_.reach;
    for (int i = 0; i < 2 * (k + 1); ++i) {
        const Action a = Action::from_index(i);
        // A refused action is a hold: the hold (i = 0) stands for all of them.
        if (i != 0 && s.check(r, a) != Rejection::none) continue;
        if (out.kids.size() <= out.count) {
            out.kids.push_back(Child{s, 0, 0, {}});
            ++kid_slots_;
        } else
            out.kids[out.count].sim = s;
        Child& c = out.kids[out.count];
        c.d = Decision{r, a};
        GivenPolicy given(a);
        NextDecision next(c.sim);
        next.decide(given);
        next.reach();
        if (c.sim.ended()) {
            const Tick t = c.sim.now();
            if (c.sim.result().status == RunStatus::ok && t < incumbent_) {
                incumbent_ = t;
                best_ = path_;
                best_.push_back(c.d);
            }
            continue;  // the slot is reused
        }
        c.est = estimate(c.sim);
        if (c.est >= incumbent_) continue;
        c.rank = a.take_task ? a.forward : a.forward > 0 ? 2 * k + 2 - a.forward : 4 * k + 4;
        ++out.count;
    }
    out.order.resize(out.count);
    for (std::size_t i = 0; i < out.count; ++i) out.order[i] = i;
    std::stable_sort(out.order.begin(), out.order.end(), [&out](std::size_t x, std::size_t y) {
        const Child &a = out.kids[x], &b = out.kids[y];
        return a.est != b.est ? a.est < b.est : a.rank < b.rank;
    });
}

bool Search::admit(const Simulation& s) {
    if (!opt_.use_table) return true;
    key_.clear();
    s.future_key(key_);
    const Observation& obs = s.rounds().observation();
    key_.push_back(obs.self);
    key_.push_back(obs.round_index);
    for (const Action& a : obs.earlier) key_.push_back(a.index());
    std::uint64_t h1 = 0x243f6a8885a308d3ULL, h2 = 0x13198a2e03707344ULL;
    for (const std::int64_t v : key_) {
        h1 = mix(h1, static_cast<std::uint64_t>(v));
        h2 = mix(h2 ^ 0xa4093822299f31d0ULL, static_cast<std::uint64_t>(v) * 0x94d049bb133111ebULL);
    }
    h1 = mix(h1, key_.size());
    h2 = mix(h2, key_.size());
    return table_.admit(h1, h2, s.now(), hits_);
}

bool Search::out_of_time() {
    // The clock is read at every node, once some schedule is known (the first dive ends with
    // one); the DFS levels' simulations are counted against the memory budget.
    if (stop_) return true;
    if (kid_slots_ * sim_bytes_ > opt_.memory_bytes) {
        stop_ = memory_stop_ = true;  // without an incumbent: no schedule (the caller says so)
        return true;
    }
    if (incumbent_ == kNever) return false;
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (opt_.progress && t - last_progress_ >= opt_.progress_every_s) {
        last_progress_ = t;
        opt_.progress(OptimumProgress{nodes_, t, to_steps(incumbent_), to_steps(root_est_)});
    }
    stop_ = t >= opt_.time_limit_s;
    return stop_;
}

// Depth-first from `root`, with the levels in frames_ instead of the call stack (a path can be
// as many decisions deep as the run has steps: a robot holds while another works a long task).
// frames_[d].order[frames_[d].next] is the child under way at level d.
void Search::expand(const Simulation& root, Tick est) {
    ++nodes_;
    if (out_of_time()) {
        stop_est_ = est;
        return;
    }
    if (frames_.empty()) frames_.resize(1);
    make_children(root, frames_[0]);
    frames_[0].next = 0;
    std::size_t depth = 0;
    while (true) {
        Frame& f = frames_[depth];
        bool down = false;
        for (; f.next < f.count; ++f.next) {
            Child& c = f.kids[f.order[f.next]];
            if (c.est >= incumbent_) break;  // sorted: so are all the others
            if (!admit(c.sim)) continue;
            path_.push_back(c.d);
            ++nodes_;
            if (out_of_time()) {
                stop_est_ = c.est;  // frames_ keeps what is left unexplored (frontier_bound)
                return;
            }
            if (frames_.size() <= depth + 1) frames_.resize(depth + 2);
            Frame& next = frames_[depth + 1];
            make_children(c.sim, next);
            next.next = 0;
            down = true;
            break;
        }
        if (down) {
            ++depth;
            continue;
        }
        f.count = 0;  // exhausted (or cut): nothing of it is left for frontier_bound
        if (depth == 0) return;
        --depth;
        path_.pop_back();
        ++frames_[depth].next;
    }
}

// After a stop: every schedule not yet looked at lies below a child not yet explored (or the
// node stopped at), each with its admissible estimate.
Tick Search::frontier_bound() const {
    Tick lb = std::min(incumbent_, stop_est_);
    for (const Frame& f : frames_)
        for (std::size_t i = f.next + 1; i < f.count; ++i)
            lb = std::min(lb, f.kids[f.order[i]].est);
    return lb;
}

OptimumResult Search::run(Simulation root, double instance_bound) {
    start_ = std::chrono::steady_clock::now();
    OptimumResult out;
    out.instance_bound = instance_bound;
    if (!opt_.initial_schedule.empty()) {
        incumbent_ = static_cast<Tick>(std::llround(opt_.initial_completion * kTicksPerStep));
        best_ = opt_.initial_schedule;
    }
    if (root.ended()) {
        incumbent_ = root.now();
        best_.clear();
    } else {
        if (opt_.use_instance_bound)
            root_ib_ = ceil_to_step(static_cast<Tick>(std::ceil(instance_bound * kTicksPerStep)));
        root_est_ = estimate(root);
        if (root_est_ < incumbent_ && admit(root)) expand(root, root_est_);
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    out.proven = !stop_;
    out.completion = incumbent_ == kNever ? INFINITY : to_steps(incumbent_);
    out.schedule = best_;
    const Tick lb = stop_ ? frontier_bound() : incumbent_;
    out.lower_bound = lb == kNever ? to_steps(root_est_) : to_steps(std::max(lb, root_est_));
    if (!stop_) out.lower_bound = out.completion;
    out.nodes = nodes_;
    out.memory_stop = memory_stop_;
    out.table_hits = hits_;
    out.root_bound = to_steps(root_est_);
    return out;
}

}  // namespace

void check_optimum_scenario(const ScenarioDef& def) {
    if (def.comm.mode != comm::CommMode::ideal)
        throw InputError(std::string("comm ") + comm::to_string(def.comm.mode) +
                         ": the optimum searches ideal decisions only (comm = ideal)");
    if (def.failure.on())
        throw InputError(
            "mtbf, failures: the optimum searches runs without robot failures (mtbf = 0, "
            "failures = none)");
}

OptimumResult solve_optimum(const ScenarioDef& def, std::uint64_t seed, std::uint64_t run,
                            const OptimumOptions& opt) {
    TaskField field;
    field.generate(def.info(), seed, run);
    return solve_optimum(def, field, seed, run, opt);
}

OptimumResult solve_optimum(const ScenarioDef& def, const TaskField& field, std::uint64_t seed,
                            std::uint64_t run, const OptimumOptions& opt) {
    check_optimum_scenario(def);
    const ScenarioInfo info = def.info();
    Simulation sim(info);
    sim.start(field, run_setup(def, run, {.seed = seed}));
    NextDecision next(sim);
    next.begin();
    next.reach();
    Search search(info, opt);
    return search.run(std::move(sim), instance_bound(info, field.load).value);
}

namespace {
class Recorder final : public EventObserver {
public:
    void on_event(const Simulation&, const Event&) override {}
    void on_decision(const Simulation&, int robot, const Action& a) override {
        decisions.push_back({robot, a});
    }
    Schedule decisions;
};
}  // namespace

Schedule record_schedule(const ScenarioDef& def, const TaskField& field, std::uint64_t seed,
                         std::uint64_t run, Policy& policy, RunResult* result) {
    check_optimum_scenario(def);
    Simulation sim(def.info());
    const KernelHost host;
    const RunContext ctx = sim.start(field, run_setup(def, run, {.seed = seed, .host = &host}));
    Recorder rec;
    const RunResult r = sim.run(policy, ctx, &rec);
    if (result) *result = r;
    return rec.decisions;
}

RunResult replay_schedule(const ScenarioDef& def, const TaskField& field, std::uint64_t seed,
                          std::uint64_t run, const Schedule& schedule) {
    Simulation sim(def.info());
    const RunContext ctx = sim.start(field, run_setup(def, run, {.seed = seed}));
    ScriptedPolicy policy(schedule);
    const RunResult r = sim.run(policy, ctx);
    if (!policy.done())
        throw std::runtime_error("replay: the run ended after " + std::to_string(policy.used()) +
                                 " of the schedule's " + std::to_string(schedule.size()) +
                                 " decisions");
    return r;
}

}  // namespace seqalloc
