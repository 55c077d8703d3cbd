// seqalloc._core.Engine: a Stepper (core/runtime/stepper.hpp) for seqalloc.env.PipelineEnv.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/kernel/lower_bounds.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "core/runtime/stepper.hpp"
#include "py_bindings.hpp"
#include "py_observation.hpp"
#include "seqalloc/fig7_state.hpp"

namespace py = pybind11;

namespace seqalloc::py_module {

namespace {

const char* rejection_name(Rejection r) {
    switch (r) {
        case Rejection::none:
            return "";
        case Rejection::out_of_range:
            return "out_of_range";
        case Rejection::task_not_free:
            return "task_not_free";
        case Rejection::no_task_here:
            return "no_task_here";
        case Rejection::abandons_task:
            return "abandons_task";
    }
    return "?";
}

class Engine {
public:
    // `base`: the estimator is also the base policy that decides for the robots the caller
    // hands it (base_step), so it is made under ideal communication too (and begins each run).
    Engine(const PyScenario& s, const std::string& estimator, bool base)
        : def_(s.def),
          encoder_(s.def.reach(), s.def.model.mu_high > 0 ? s.def.model.mu_high : 1.0) {
        if (base && estimator.empty())
            throw py::value_error("base: needs an estimator (the policy that decides)");
        if (!estimator.empty() && (base || def_.comm.mode != comm::CommMode::ideal)) {
            const PolicyLibrary& lib = PolicyLibrary::cached(estimator);
            estimator_ = lib.create(lib.checked(PolicyConfig{}, kOptionRun));
        }
        stepper_ = std::make_unique<Stepper>(def_, estimator_.get());
    }

    // Each episode on a new Stepper: the kernel's decision rounds keep their round under way
    // (its pending deciders), so an episode reset in its middle started the next one with them.
    void reset(std::uint64_t seed, std::uint64_t run) {
        if (stepper_->started()) stepper_ = std::make_unique<Stepper>(def_, estimator_.get());
        base_refusals_ = 0;
        stepper_->reset(seed, run);
    }
    int agent() const { return stepper_->agent(); }
    bool ended() const { return !stepper_->started() || stepper_->ended(); }
    int actions() const { return stepper_->actions(); }
    int state_size() const { return encoder_.size(); }

    // The Fig. 7 state of the decider (the DQN plugin's encoding), float32[3k + 4].
    py::array_t<float> state() const {
        py::array_t<float> a(encoder_.size());
        if (agent() >= 0) {
            encoder_.encode(stepper_->observation(), a.mutable_data());
        } else {
            std::fill(a.mutable_data(), a.mutable_data() + encoder_.size(), 0.0f);
        }
        return a;
    }
    py::array_t<std::int8_t> mask() const {
        py::array_t<std::int8_t> a(actions());
        stepper_->mask(
            std::span<std::int8_t>(a.mutable_data(), static_cast<std::size_t>(actions())));
        return a;
    }
    // Applies action index i; returns the refusal's name ("" when applied) and every robot's
    // reward since the previous step.
    py::tuple step(int i) {
        if (ended()) throw py::value_error("step: the episode is over (reset first)");
        if (i < 0 || i >= actions())
            throw py::value_error(fmt::format(
                "action {}: must be an index in [0, {}] (2(k+1) actions)", i, actions() - 1));
        const Rejection why = stepper_->step(Action::from_index(i));
        const auto r = stepper_->rewards();
        py::tuple rewards(r.size());
        for (std::size_t j = 0; j < r.size(); ++j) rewards[j] = r[j];
        return py::make_tuple(rejection_name(why), rewards);
    }
    // Everything the environment needs after a step, in one call: (refusal, rewards, agent,
    // state, mask, Observation), agent -1 and None for the last three once the run ended.
    py::tuple step_and_select(int i) {
        py::tuple stepped = step(i);
        return py::make_tuple(stepped[0], stepped[1], agent(), current_state(), current_mask(),
                              current_observation());
    }
    // The base policy decides for each robot r with handed[r] != 0 while it is the decider;
    // then (rewards summed over those decisions, agent, state, mask, Observation) of the next
    // decision, as step_and_select gives them.
    py::tuple base_step(const std::vector<bool>& handed) {
        if (!base_policy()) throw py::value_error("base_step: the engine has no base policy");
        if (handed.size() != static_cast<std::size_t>(def_.model.robots))
            throw py::value_error(
                fmt::format("base_step: one flag per robot ({})", def_.model.robots));
        std::vector<double> sum(handed.size(), 0.0);
        while (agent() >= 0 && handed[static_cast<std::size_t>(agent())]) {
            decide_with_base();
            const auto r = stepper_->rewards();
            for (std::size_t j = 0; j < r.size(); ++j) sum[j] += r[j];
        }
        py::tuple rewards(sum.size());
        for (std::size_t j = 0; j < sum.size(); ++j) rewards[j] = sum[j];
        return py::make_tuple(rewards, agent(), current_state(), current_mask(),
                              current_observation());
    }
    py::object current_state() const { return agent() < 0 ? py::none() : py::object(state()); }
    py::object current_mask() const { return agent() < 0 ? py::none() : py::object(mask()); }
    py::object current_observation() const {
        return agent() < 0 ? py::none() : py::cast(observation());
    }
    pyobs::OwnedObservation observation() const {
        if (agent() < 0)
            throw py::value_error("observation: no robot decides (the episode is over)");
        return pyobs::OwnedObservation::copy(stepper_->observation());
    }
    py::dict result() const;
    std::string render() const;
    double now() const { return to_steps(stepper_->simulation().now()); }

private:
    Policy* base_policy() const { return estimator_.get(); }
    // The decision as the kernel makes it with a policy (Simulation::decide): the first
    // proposal the engine accepts, else a hold; every refused proposal counts as an invalid
    // action. The Stepper applies the chosen action and counts a refused hold itself, which the
    // kernel does not: base_refusals_ carries the difference.
    void decide_with_base() {
        proposals_.clear();
        base_policy()->rank(stepper_->observation(), proposals_);
        const Action* chosen = nullptr;
        for (const Action& a : proposals_) {
            if (stepper_->check(a) == Rejection::none) {
                chosen = &a;
                break;
            }
            ++base_refusals_;
        }
        const Action act = chosen ? *chosen : Action{0, false};
        if (stepper_->step(act) != Rejection::none) --base_refusals_;
    }

    ScenarioDef def_;
    dqn::Fig7Encoder encoder_;
    PolicyPtr estimator_;
    std::unique_ptr<Stepper> stepper_;
    ActionList proposals_;
    std::int64_t base_refusals_ = 0;  // the kernel's count less the Stepper's (decide_with_base)
};

py::dict Engine::result() const {
    const RunResult& r = stepper_->result();
    py::dict d;
    d["status"] = to_string(r.status);
    d["completion_time"] = r.completion_steps;
    d["wait_steps"] = r.wait_steps;
    d["hold_steps"] = r.hold_steps;
    d["events"] = r.events;
    d["decisions"] = r.decisions;
    d["rounds"] = r.rounds;
    d["invalid_actions"] =
        static_cast<std::uint64_t>(static_cast<std::int64_t>(r.invalid_actions) + base_refusals_);
    d["trace_hash"] = fmt::format("{:016x}", r.trace_hash);
    d["tasks_done"] = r.tasks_done;
    d["total_load"] = r.total_load;
    d["stale_decisions"] = r.comm.stale_decisions;
    d["estimated_actions"] = r.comm.estimated_actions;
    // Robot failures (docs/model.md): the run_data scalars of the same names.
    d["robot_failures"] = r.failure.failures;
    d["repairs"] = r.failure.repairs;
    d["tasks_lost"] = r.failure.tasks_lost;
    d["tasks_released"] = r.failure.tasks_released;
    d["work_lost_steps"] = r.failure.work_lost_steps;
    d["splits"] = r.failure.splits;
    d["split_steps"] = r.failure.split_steps;
    d["split_max_steps"] = r.failure.split_max_steps;
    // The run's proven bound (docs/model.md, "A bound for every run"): from the realised loads,
    // so only once the episode is over, and only without robot failures.
    const Simulation& sim = stepper_->simulation();
    if (sim.ended() && !def_.failure.on())
        d["instance_bound"] = instance_bound(sim.info(), sim.field().load).value;
    else
        d["instance_bound"] = py::none();
    return d;
}

// One line per robot and a strip of the pipeline around the robots: task status per segment
// ('.' done, 'o' free, '#' assigned), robots as digits.
std::string Engine::render() const {
    const Simulation& sim = stepper_->simulation();
    std::string out = fmt::format(
        "t = {:.3f}  tasks done {}/{}  deciding: {}\n", now(), sim.result().tasks_done,
        def_.model.segments, agent() < 0 ? std::string("-") : fmt::format("robot_{}", agent()));
    int lo = def_.model.segments, hi = 0;
    for (const RobotView& r : sim.robots()) {
        lo = std::min(lo, r.position);
        hi = std::max(hi, r.hop_target);
        out += fmt::format("  robot_{:<3} segment {:>5}  {:<8}  task {}\n", r.id, r.position,
                           std::string(r.activity == Activity::deciding ? "deciding" : "busy"),
                           r.task_segment);
    }
    const int from = std::max(1, lo - def_.reach()),
              to = std::min(def_.model.segments, hi + 2 * def_.reach());
    out += fmt::format("  segments {}..{}: ", from, to);
    for (int s = from; s <= to; ++s) {
        const TaskStatus t = sim.tasks()[static_cast<std::size_t>(s)].status;
        out += t == TaskStatus::done   ? '.'
               : t == TaskStatus::free ? 'o'
               : t == TaskStatus::lost ? 'x'
                                       : '#';
    }
    return out + "\n";
}

}  // namespace

void bind_engine(py::module_& m) {
    py::class_<Engine>(m, "Engine",
                       "One run at a time, decision by decision (the environment's engine).")
        .def(py::init<const PyScenario&, const std::string&, bool>(), py::arg("scenario"),
             py::arg("estimator") = "greedy", py::arg("base") = false)
        .def("reset", &Engine::reset, py::arg("seed"), py::arg("run"))
        .def_property_readonly("agent", &Engine::agent)
        .def_property_readonly("ended", &Engine::ended)
        .def_property_readonly("actions", &Engine::actions)
        .def_property_readonly("state_size", &Engine::state_size)
        .def_property_readonly("now", &Engine::now)
        .def("state", &Engine::state)
        .def("mask", &Engine::mask)
        .def("step", &Engine::step, py::arg("action"))
        .def("step_and_select", &Engine::step_and_select, py::arg("action"),
             "step, then (refusal, rewards, agent, state, mask, observation) of the next decision")
        .def("base_step", &Engine::base_step, py::arg("handed"),
             "the base policy decides for the handed robots while they decide; then (rewards "
             "summed, agent, state, mask, observation) of the next decision")
        .def("observation", &Engine::observation)
        .def("result", &Engine::result)
        .def("render", &Engine::render);
}

}  // namespace seqalloc::py_module
