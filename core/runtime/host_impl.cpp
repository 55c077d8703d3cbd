#include "core/runtime/host_impl.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/kernel/decision_rounds.hpp"
#include "core/kernel/next_decision.hpp"
#include "core/runtime/plugin_loader.hpp"

namespace seqalloc {

namespace {

// Proposes a list ranked elsewhere (by one rank_batch call for many sandboxes).
class Ranked final : public Policy {
public:
    const ActionList* list = nullptr;
    void rank(const Observation&, ActionList& out) override {
        out.insert(out.end(), list->begin(), list->end());
    }
};

class KernelSandbox final : public Sandbox {
public:
    explicit KernelSandbox(const ScenarioInfo& info) : sim_(info) {}
    KernelSandbox(const KernelSandbox&) = default;

    Simulation& sim() { return sim_; }

    std::unique_ptr<Sandbox> clone() const override {
        return std::make_unique<KernelSandbox>(*this);
    }
    void assign(const Sandbox& other) override {
        sim_ = static_cast<const KernelSandbox&>(other).sim_;
    }
    Rejection force(int robot, const Action& a) override { return sim_.force(robot, a); }
    double advance(Policy& base, double steps) override {
        const Tick until = until_after(steps);
        const double before = sim_.progress_at(sim_.now());
        sim_.advance(base, until);
        return reward_since(before, until);
    }
    bool ended() const override { return sim_.ended(); }
    double now_steps() const override { return to_steps(sim_.now()); }
    bool assume_failures(double mtbf_steps, Rng& rng) override {
        sim_.assume_failures(mtbf_steps * static_cast<double>(kTicksPerStep), rng);
        return true;
    }
    // Sandbox::value (seqalloc/host.hpp): a robot's value at its next decision.
    bool value(Policy& valuer, int robot, double& v) override {
        Observation obs;
        obs.scenario = &sim_.info();
        obs.now = sim_.now();
        std::vector<RobotView> robots(sim_.robots().begin(), sim_.robots().end());
        std::vector<TaskView> tasks(sim_.tasks().begin(), sim_.tasks().end());
        obs.robots = robots;
        obs.tasks = tasks;
        v = 0;
        if (sim_.ended()) {  // nothing left to gather; still says whether valuer has a value
            double unused = 0;
            return valuer.value(obs, unused);
        }
        for (std::size_t i = 0; i < robots.size(); ++i) {
            RobotView& me = robots[i];
            // A finished or failed robot has nothing more to gather.
            if (me.activity == Activity::finished || !me.alive() || (robot >= 0 && me.id != robot))
                continue;
            const RobotView was = me;
            const int seg = was.task_segment;  // its task's, -1 when none
            const TaskView task_was = seg >= 0 ? tasks[static_cast<std::size_t>(seg)] : TaskView{};
            // Its action ends (the kernel says what that still earns); it decides next there.
            const double rest = sim_.finish_action(static_cast<int>(i), robots, tasks);
            obs.self = me.id;
            double one = 0;
            const bool has = valuer.value(obs, one);
            me = was;
            if (seg >= 0) tasks[static_cast<std::size_t>(seg)] = task_was;
            if (!has) return false;
            v += rest + one;
        }
        return true;
    }

    Tick until_after(double steps) const {
        return sim_.now() + static_cast<Tick>(std::llround(steps * kTicksPerStep));
    }
    double reward_since(double before, Tick until) const {
        return sim_.progress_at(sim_.ended() ? sim_.now() : until) - before;
    }

private:
    Simulation sim_;
};

// One sandbox of advance_all: where it stops and its progress at the start.
struct Lane {
    KernelSandbox* box = nullptr;
    Tick until = 0;
    double before = 0;
};

}  // namespace

void KernelHost::advance_all(std::span<Sandbox* const> boxes, Policy& base, double steps,
                             std::span<double> rewards) const {
    if (!base.rank_batch({}, {})) {  // one by one, in order: the base may draw or keep state
        for (std::size_t i = 0; i < boxes.size(); ++i) rewards[i] = boxes[i]->advance(base, steps);
        return;
    }
    std::vector<Lane> lanes(boxes.size());
    std::vector<std::size_t> active(boxes.size()), waiting;
    for (std::size_t i = 0; i < boxes.size(); ++i) {
        auto* box = static_cast<KernelSandbox*>(boxes[i]);  // this host's (make_sandbox)
        lanes[i] = {box, box->until_after(steps), box->sim().progress_at(box->sim().now())};
        NextDecision(box->sim()).begin();
        active[i] = i;
    }
    std::vector<const Observation*> obs;
    std::vector<ActionList> ranked;
    Ranked answer;
    while (!active.empty()) {
        // Every lane runs to its next decision (paused) or to its end.
        waiting.clear();
        for (std::size_t i : active)
            if (NextDecision(lanes[i].box->sim()).reach(lanes[i].until)) waiting.push_back(i);
        obs.clear();
        for (std::size_t i : waiting)
            obs.push_back(&NextDecision(lanes[i].box->sim()).observation());
        ranked.resize(std::max(ranked.size(), waiting.size()));
        for (std::size_t j = 0; j < waiting.size(); ++j) ranked[j].clear();
        base.rank_batch(obs, std::span<ActionList>(ranked.data(), waiting.size()));
        for (std::size_t j = 0; j < waiting.size(); ++j) {
            answer.list = &ranked[j];
            NextDecision(lanes[waiting[j]].box->sim()).decide(answer);  // then the round's next
        }
        active.swap(waiting);
    }
    for (std::size_t i = 0; i < boxes.size(); ++i) {
        NextDecision(lanes[i].box->sim()).end();
        rewards[i] = lanes[i].box->reward_since(lanes[i].before, lanes[i].until);
    }
}

void sample_field(const Observation& obs, Rng& rng, TaskField& out) {
    const ScenarioInfo& info = *obs.scenario;
    const auto n = static_cast<std::size_t>(info.segments) + 1;
    out.load.assign(n, 0);
    out.leak.assign(n, 0);
    // Work already spent on each task someone is on (then it lasts longer). Found from the
    // robots, not the task's holder: under a protocol the two may disagree.
    std::vector<Tick> elapsed(n, -1);
    for (const RobotView& h : obs.robots)
        if (h.activity == Activity::working && h.task_segment >= 1 &&
            h.task_segment <= info.segments) {
            Tick& e = elapsed[static_cast<std::size_t>(h.task_segment)];
            e = std::max(e, obs.now - h.work_started);
        }
    for (int s = 1; s <= info.segments; ++s) {
        const TaskView& t = obs.tasks[static_cast<std::size_t>(s)];
        if (t.status == TaskStatus::done) {
            out.load[static_cast<std::size_t>(s)] = static_cast<std::int32_t>(t.done_load);
            continue;
        }
        const Tick spent = elapsed[static_cast<std::size_t>(s)];
        std::int32_t load = 0;
        for (int attempt = 0; attempt < 64; ++attempt) {
            bool leaks = false;
            load = TaskField::draw_prior(info, s, rng, rng, leaks);
            if (static_cast<Tick>(load) * kTicksPerStep > spent) break;
        }
        if (static_cast<Tick>(load) * kTicksPerStep <= spent)
            load = static_cast<std::int32_t>(spent / kTicksPerStep +
                                             1);  // the prior's tail is exhausted
        out.load[static_cast<std::size_t>(s)] = load;
    }
}

std::unique_ptr<Sandbox> KernelHost::make_sandbox(const Observation& obs, Rng& rng) const {
    auto box = std::make_unique<KernelSandbox>(*obs.scenario);
    TaskField field;
    sample_field(obs, rng, field);
    // A lookahead model decides on the true state of its own world: ideal rounds (that can
    // stop at each decision for advance_all).
    box->sim().restore(obs, field, std::make_unique<IdealRounds>());
    return box;
}

PolicyPtr KernelHost::create_policy(const std::string& spec, const PolicyConfig& config) const {
    return PolicyLibrary::cached(spec).create(config);  // loaded once per process
}

}  // namespace seqalloc
