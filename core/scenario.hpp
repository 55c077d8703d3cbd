// core/scenario.hpp — a scenario definition with every default in one place, and its checks.
//
//   ScenarioDef def = default_scenario();   // case 1 of Table II
//   def.robots = 7;
//   validate(def);                          // throws InputError naming the field and range
//   ScenarioInfo info = def.info();
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "events/comm/comm_config.hpp"
#include "seqalloc/types.hpp"

namespace seqalloc {

// Bad user input: one line naming the field and its allowed range; the CLI exits with 2.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct ScenarioDef {
    std::string name = "case1";
    int segments = 300;            // n_s: "the first 300 tasks" (§V-A)
    double segment_length = 3.0;   // l_seg, metres
    double comm_range = 12.0;      // l_wc, metres
    int move_steps = 1;            // n_l
    int robots = 5;                // n_r
    int high_every = 5;            // l_sens
    double mu_low = 2.0;           // μ_l
    double mu_high = 25.0;         // μ_h
    double mu_leak = 50.0;         // μ_lek
    double p_leak = 0.005;         // p_lek
    double alpha = 0.2;            // σ = α μ
    std::uint64_t seed = 1;        // campaign seed: run r uses streams of (seed, r)
    comm::CommConfig comm;         // how information travels (issue 5); default ideal: it just arrives

    int reach() const;             // k = l_wc / l_seg (validated whole ≥ 1)
    ScenarioInfo info() const;

    // Every value as (key, text) in a fixed order: stored as run_param, hashed for identity.
    // The communication keys are included only when comm != ideal, so ideal scenarios keep
    // the identity they had before the protocol layer existed.
    std::vector<std::pair<std::string, std::string>> params() const;
    // SHA-256 (hex) of the model parameters (everything but name and seed).
    std::string hash() const;
};

ScenarioDef default_scenario();
void validate(const ScenarioDef& def);  // throws InputError

}  // namespace seqalloc
