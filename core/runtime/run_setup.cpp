#include "core/runtime/run_setup.hpp"

namespace seqalloc {

RunStart::RunStart(const ScenarioDef& def, std::uint64_t run_number, const RunOverrides& with)
    : plan_(def.failure_plan()) {
    seed = with.seed.value_or(def.seed);
    run = run_number;
    host = with.host;
    comm = def.comm;
    estimator = with.estimator;
    failures = &plan_;
}

RunStart run_setup(const ScenarioDef& def, std::uint64_t run, const RunOverrides& with) {
    return RunStart(def, run, with);
}

}  // namespace seqalloc
