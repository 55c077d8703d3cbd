#include "core/runtime/host_impl.hpp"

#include <algorithm>
#include <cmath>

#include "core/kernel/decision_rounds.hpp"
#include "core/runtime/plugin_loader.hpp"

namespace seqalloc {

namespace {

class KernelSandbox final : public Sandbox {
public:
    explicit KernelSandbox(const ScenarioInfo& info) : sim_(info) {}
    KernelSandbox(const KernelSandbox&) = default;

    Simulation& sim() { return sim_; }

    std::unique_ptr<Sandbox> clone() const override {
        return std::make_unique<KernelSandbox>(*this);
    }
    Rejection force(int robot, const Action& a) override { return sim_.force(robot, a); }
    double advance(Policy& base, double steps) override {
        const Tick start = sim_.now();
        const Tick until = start + static_cast<Tick>(std::llround(steps * kTicksPerStep));
        const double before = sim_.progress_at(start);
        sim_.advance(base, until);
        return sim_.progress_at(sim_.ended() ? sim_.now() : until) - before;
    }
    bool ended() const override { return sim_.ended(); }
    double now_steps() const override { return to_steps(sim_.now()); }

private:
    Simulation sim_;
};

}  // namespace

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
    // A lookahead model decides on the true state of its own world: ideal rounds.
    box->sim().restore(obs, field, ideal_rounds());
    return box;
}

PolicyPtr KernelHost::create_policy(const std::string& spec, const PolicyConfig& config) const {
    return PolicyLibrary::cached(spec).create(config);  // loaded once per process
}

}  // namespace seqalloc
