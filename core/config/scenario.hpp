// core/config/scenario.hpp — a scenario definition, its key table and its checks.
//
//   ScenarioDef def = default_scenario();   // case 1 of Table II
//   def.model.robots = 7;
//   validate(def);                          // throws InputError naming the field and range
//   ScenarioInfo info = def.info();
//
// Every key is one row of scenario_table() (or of comm::comm_keys() for the communication
// keys): name, member, default (the member's initial value below), range, unit and help.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/base/key_table.hpp"
#include "core/world/comm/comm_config.hpp"
#include "core/world/failure_config.hpp"
#include "seqalloc/types.hpp"

namespace seqalloc {

struct ScenarioDef {
    std::string name = "case1";
    // n_s, n_l, n_r, l_sens, μ_l, μ_h, μ_lek, p_lek, α with the defaults of case 1 (Table II;
    // n_s = 300: "the first 300 tasks", §V-A). Its `reach` is not a key: info() derives it.
    ScenarioInfo model;
    double segment_length = 3.0;  // l_seg, metres
    double comm_range = 12.0;     // l_wc, metres
    std::uint64_t seed = 1;       // campaign seed: run r uses streams of (seed, r)
    comm::CommConfig comm;        // how information travels; default ideal: it just arrives
    FailureConfig failure;        // robot failures (mtbf, failures, repair, failure_work); off

    int reach() const;  // k = l_wc / l_seg (validated whole ≥ 1)
    // The robot failures the kernel runs (RunSetup::failures); off: none. Throws InputError
    // on a scripted list that validate() refuses.
    FailurePlan failure_plan() const { return make_plan(failure, model.robots); }
    ScenarioInfo info() const;  // `model` with its reach

    // Every value as (key, text) in the order of the key tables, hashed for identity (run keys,
    // hash()). The communication keys are included only when comm != ideal, and the failure
    // keys only when failures are on, so scenarios without them keep the identity they had
    // before those layers existed. run_param stores
    // every key, typed, from the same tables (stored_params in results/result_store.hpp).
    std::vector<std::pair<std::string, std::string>> params() const;
    // SHA-256 (hex) of the model parameters (everything but name and seed).
    std::string hash() const;
};

ScenarioDef default_scenario();
// Every row's range, then the checks across keys (l_wc / l_seg whole, the comm checks, the
// scripted failures against the robot count).
void validate(const ScenarioDef& def);  // throws InputError

// The scenario's own keys, in the order of params(); the communication keys follow them in
// the scenario's key list (comm::comm_keys()).
keys::Table<ScenarioDef> scenario_table() noexcept;

// Whether a scenario or communication key has an effect in `def` (its row's keys::only
// condition holds; true for a row without one and for names that are no key), and the
// condition as text ("" for none). A key the user gives (a flag, a file's or a campaign's
// key, a Python override) where it has no effect is refused, not ignored: docs/model.md.
bool key_effective(const ScenarioDef& def, std::string_view key);
std::string_view key_condition(std::string_view key);
// "loss_rate: has no effect here; it applies only when ...", naming `key` as `shown` ("--loss_rate").
InputError ineffective_error(std::string_view key, std::string_view shown = {});
// Throws ineffective_error for the first key of `given` without an effect in `def`.
void refuse_ineffective(const ScenarioDef& def, const std::vector<std::string>& given);

// Whether `key` is one of the robot-failure rows (mtbf, failures, repair, failure_work).
bool is_failure_key(std::string_view key) noexcept;

}  // namespace seqalloc
