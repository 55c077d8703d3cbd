#include "core/runtime/experience.hpp"

#include <cmath>

#include "core/kernel/simulation.hpp"
#include "core/kernel/task_field.hpp"
#include "core/runtime/host_impl.hpp"
#include "core/runtime/run_setup.hpp"

namespace seqalloc {

namespace {

// Wraps the behaviour policy: encodes the state at every decision (before the
// behaviour ranks), learns the applied action from on_decision, and accumulates the
// per-step rewards of each robot's open transition from the events.
class Recorder final : public Policy, public EventObserver {
public:
    Recorder(Policy& inner, const StateEncoder& enc, const ScenarioInfo& info, double gamma,
             std::uint64_t run, std::vector<Transition>& out)
        : inner_(inner),
          enc_(enc),
          dim_(static_cast<std::size_t>(enc.size())),
          gamma_(gamma),
          run_(run),
          out_(out),
          move_steps_(info.move_steps) {
        const auto n = static_cast<std::size_t>(info.robots);
        open_.assign(n, Open{});
        pending_.assign(n, std::vector<float>(dim_, 0.0f));
    }

    void begin_run(const RunContext& ctx) override { inner_.begin_run(ctx); }

    void rank(const Observation& obs, ActionList& out) override {
        const auto r = static_cast<std::size_t>(obs.me().id);
        enc_.encode(obs, pending_[r].data());
        if (open_[r].active) close(r, obs.now_steps(), &pending_[r], false);
        inner_.rank(obs, out);
    }

    void on_decision(const Simulation& sim, int robot, const Action& action) override {
        const auto r = static_cast<std::size_t>(robot);
        Open& o = open_[r];
        o.active = true;
        o.t0 = to_steps(sim.now());
        o.tr = Transition{};
        o.tr.state = pending_[r];
        o.tr.action = action.index();
        o.tr.run = run_;
        o.tr.robot = robot;
        o.tr.time = o.t0;
    }

    void on_event(const Simulation& sim, const Event& e) override {
        if (e.robot < 0) return;
        const auto r = static_cast<std::size_t>(e.robot);
        if (!open_[r].active) return;
        const double now = to_steps(sim.now());
        if (e.type == EventType::hop_arrive) {
            // One segment over the n_l steps of the hop: 1/n_l per step.
            credit(r, now - move_steps_ - open_[r].t0, move_steps_, 1.0 / move_steps_);
        } else if (e.type == EventType::task_complete) {
            const double started = sim.robots()[r].work_started_steps();
            credit(r, started - open_[r].t0, now - started, 1.0);  // one task unit per step worked
        }
    }

    void finish(double end) {
        for (std::size_t r = 0; r < open_.size(); ++r)
            if (open_[r].active) close(r, end, nullptr, true);
    }

    // The behaviour unrecorded, to estimate an action that did not arrive (protocol modes):
    // an estimate is not a decision, so it must not open or close a transition.
    Policy& estimator() noexcept { return unrecorded_; }

private:
    class Unrecorded final : public Policy {
    public:
        explicit Unrecorded(Policy& inner) : inner_(inner) {}
        void begin_run(const RunContext&) override {}  // the recorder begins the behaviour
        void rank(const Observation& obs, ActionList& out) override { inner_.rank(obs, out); }

    private:
        Policy& inner_;
    };

    struct Open {
        bool active = false;
        double t0 = 0;
        Transition tr;
    };

    // Adds `per_step` for `count` steps starting `offset` steps after the decision.
    void credit(std::size_t r, double offset, double count, double per_step) {
        Transition& t = open_[r].tr;
        t.reward += count * per_step;
        if (gamma_ == 1.0) {
            t.reward_disc += count * per_step;
        } else {
            t.reward_disc += per_step * std::pow(gamma_, offset) * (1.0 - std::pow(gamma_, count)) /
                             (1.0 - gamma_);
        }
    }

    void close(std::size_t r, double now, const std::vector<float>* next, bool terminal) {
        Open& o = open_[r];
        o.tr.duration = now - o.t0;
        o.tr.terminal = terminal;
        o.tr.next_state = next ? *next : std::vector<float>(dim_, 0.0f);
        out_.push_back(std::move(o.tr));
        o.active = false;
    }

    Policy& inner_;
    const StateEncoder& enc_;
    std::size_t dim_;
    double gamma_;
    std::uint64_t run_;
    std::vector<Transition>& out_;
    int move_steps_;
    std::vector<Open> open_;
    std::vector<std::vector<float>> pending_;
    Unrecorded unrecorded_{inner_};
};

// One run of the scenario, its communication included (ideal by default).
RunResult simulate(const ScenarioDef& def, std::uint64_t seed, std::uint64_t run, const Host& host,
                   Policy& policy, EventObserver* observer, Policy* estimator) {
    const ScenarioInfo info = def.info();
    Simulation sim(info);
    TaskField field;
    field.generate(info, seed, run);
    const RunContext ctx = sim.start(
        field, run_setup(def, run, {.seed = seed, .host = &host, .estimator = estimator}));
    return sim.run(policy, ctx, observer);
}

}  // namespace

ExperienceCollector::ExperienceCollector(const ScenarioDef& def, std::uint64_t train_seed)
    : def_(def), seed_(train_seed) {}

double ExperienceCollector::run_one(Policy& behaviour, const StateEncoder& encoder,
                                    std::uint64_t run, double gamma, std::vector<Transition>& out) {
    Recorder rec(behaviour, encoder, def_.info(), gamma, run, out);
    simulated_.push_back(run);
    const RunResult res = simulate(def_, seed_, run, host_, rec, &rec, &rec.estimator());
    rec.finish(res.completion_steps);
    return res.status == RunStatus::ok ? res.completion_steps : -1.0;
}

CollectStats ExperienceCollector::collect(Policy& behaviour, const StateEncoder& encoder,
                                          std::size_t tuples, double gamma,
                                          std::vector<Transition>& out) {
    CollectStats st;
    double sum = 0;
    const std::size_t start = out.size();
    while (out.size() - start < tuples) {
        const double c = run_one(behaviour, encoder, next_run_++, gamma, out);
        ++st.runs;
        if (c < 0)
            ++st.runs_not_ok;
        else
            sum += c;
    }
    if (st.runs > st.runs_not_ok)
        st.mean_completion = sum / static_cast<double>(st.runs - st.runs_not_ok);
    return st;
}

CollectStats ExperienceCollector::evaluate(Policy& behaviour, int runs) {
    CollectStats st;
    double sum = 0;
    for (int i = 0; i < runs; ++i) {
        const std::uint64_t run = kEvalRunBase + static_cast<std::uint64_t>(i);
        simulated_.push_back(run);
        const RunResult res = simulate(def_, seed_, run, host_, behaviour, nullptr, nullptr);
        ++st.runs;
        if (res.status != RunStatus::ok)
            ++st.runs_not_ok;
        else
            sum += res.completion_steps;
    }
    if (st.runs > st.runs_not_ok)
        st.mean_completion = sum / static_cast<double>(st.runs - st.runs_not_ok);
    return st;
}

LocalTrainerHost::LocalTrainerHost(const ScenarioDef& def, const std::string& baseline_plugin)
    : collector_(def, def.seed), info_(def.info()) {
    static KernelHost host;  // caches the plugin library for the process
    baseline_ = host.create_policy(baseline_plugin, {});
}

LocalTrainerHost::~LocalTrainerHost() = default;

}  // namespace seqalloc
