// core/runtime/run_setup.hpp — the one way a scenario's run starts: its RunSetup, built from
// the scenario definition and a run number.
//
//   TaskField field;  field.generate(def.info(), def.seed, run);
//   const RunContext ctx = sim.start(field, run_setup(def, run, {.host = &host}));
//   const RunStart s = run_setup(def, run, {.seed = seed, .estimator = est});  // kept a while
//
// The seed, the run, the communication and the robot failures (def.failure_plan(), owned by the
// RunStart) all come from `def`; what the scenario does not say (the host, a protocol run's
// estimator) and a seed other than def.seed are named overrides. A RunStart is the RunSetup
// Simulation::start takes; keep it until start() returns (the temporary of one full
// expression, as above, lives that long). RunSetup has no other public constructor than
// RunSetup::bare() (kernel tests on a bare ScenarioInfo), so no site fills one by hand and
// none can forget the failure plan.
#pragma once
#include <cstdint>
#include <optional>

#include "core/config/scenario.hpp"
#include "core/kernel/simulation.hpp"

namespace seqalloc {

// What a caller sets that `def` does not (C++20 designated initializers name them).
struct RunOverrides {
    // The streams' seed, when not def.seed (Stepper::reset's, a training seed, the optimum's).
    std::optional<std::uint64_t> seed = std::nullopt;
    const Host* host = nullptr;   // RunContext::host (sandboxes, other policies)
    Policy* estimator = nullptr;  // RunSetup::estimator (comm = chain | aloha)
};

class RunStart final : public RunSetup {
public:
    RunStart(const RunStart&) = delete;
    RunStart& operator=(const RunStart&) = delete;
    // def.failure_plan() (off: none), which `failures` points to.
    const FailurePlan& plan() const noexcept { return plan_; }

private:
    friend RunStart run_setup(const ScenarioDef& def, std::uint64_t run, const RunOverrides& with);
    RunStart(const ScenarioDef& def, std::uint64_t run, const RunOverrides& with);

    FailurePlan plan_;
};

// Run `run` of `def`. Throws InputError when def's scripted failures are invalid (validate()
// refuses them first).
RunStart run_setup(const ScenarioDef& def, std::uint64_t run, const RunOverrides& with = {});

}  // namespace seqalloc
