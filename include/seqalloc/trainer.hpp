// seqalloc/trainer.hpp — the optional training entry point of a policy plugin.
//
// A learning policy exports, beside its policy, a seqalloc_trainer_v1 whose train()
// the CLI (`seqalloc train`) calls with a TrainerHost. The host owns the simulator:
// it runs training-stream simulations with any behaviour policy the trainer gives it
// and hands back one SMDP transition per decision. The trainer owns everything else
// (the state encoding, the network, the update rule, the model file).
//
//   static int train(seqalloc::TrainerHost* host, const seqalloc::PolicyConfig* cfg,
//                    const char* out, char* err, std::size_t err_len);
//   static const seqalloc_trainer_v1 kTrainer = {SEQALLOC_TRAINER_API_VERSION,
//                                               sizeof(seqalloc_trainer_v1), &train};
//   SEQALLOC_POLICY_PLUGIN_WITH_TRAINER(Mine, "mine", "1.0", &kTrainer)
//
// Transitions (docs/dqn.md): a transition starts when robot i applies an action at
// time t and ends when robot i next decides (t + tau) or the run ends (terminal).
// Per time step, the reward of §IV-C is r = task units completed + segments moved;
// `reward` is its plain sum over the tau steps, `reward_disc` the per-step discounted
// sum sum_j gamma^j r_{t+j} with the gamma given to collect(). A trainer picks one
// (semi-Markov: bootstrap with gamma^tau, or per-decision: bootstrap with gamma).
//
// Training runs never reuse an evaluation run: their run numbers start at
// kTrainingRunBase = 2^63, and `seqalloc run` accepts run numbers below 2^62 only.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "seqalloc/observation.hpp"
#include "seqalloc/policy.hpp"

namespace seqalloc {

inline constexpr std::uint64_t kTrainingRunBase = 1ULL << 63;

// Turns an Observation into the fixed-length vector a learner uses.
class StateEncoder {
public:
    virtual ~StateEncoder() = default;
    virtual int size() const = 0;
    virtual void encode(const Observation& obs, float* out) const = 0;
};

struct Transition {
    std::vector<float> state, next_state;  // next_state is all zero when terminal
    int action = 0;                        // Action::index() of the applied action
    double reward = 0;                     // sum of r over the action's steps
    double reward_disc = 0;                // sum_j gamma^j r_{t+j}
    double duration = 0;                   // tau, time steps from decision to next decision
    bool terminal = false;
    std::uint64_t run = 0;  // run number (>= kTrainingRunBase)
    int robot = 0;
    double time = 0;  // decision time, steps
};

struct CollectStats {
    std::uint64_t runs = 0;
    double mean_completion = 0;  // of the runs that finished
    std::uint64_t runs_not_ok = 0;
};

class TrainerHost {
public:
    virtual ~TrainerHost() = default;
    // The training scenario (priors only).
    virtual const ScenarioInfo& scenario() const = 0;
    // The trainer's own stream (minibatch sampling, weight initialisation), derived by the
    // host from the training seed; the seed itself is not given, so no trainer can rebuild
    // the loads of the training runs. Every call returns the same stream from its start.
    virtual Rng training_rng() const = 0;
    // The baseline behaviour policy of §IV-D (greedy), owned by the host.
    virtual Policy& baseline() = 0;
    // Runs fresh training runs with `behaviour` until at least `tuples` transitions are
    // appended to `out` (whole runs: the last run's tuples are all kept). Run numbers
    // continue across calls. The host also records every transition it hands out.
    virtual CollectStats collect(Policy& behaviour, const StateEncoder& encoder, std::size_t tuples,
                                 double gamma, std::vector<Transition>& out) = 0;
    // Mean completion time of `behaviour` on `runs` fresh training runs (model selection;
    // these are training-stream runs, never evaluation runs). Records nothing.
    virtual CollectStats evaluate(Policy& behaviour, int runs) = 0;
    // Progress of the optimisation; the host draws a progress line (updates, loss, ETA).
    virtual void progress(std::int64_t done, std::int64_t total, double loss) = 0;
    virtual void log(const std::string& line) = 0;
    // A text description of the model written (its header), stored with the model row.
    virtual void model_info(const std::string& text) = 0;
    // Appended, so only present when the trainer's PolicyConfig has kHostApiKey >= 2 (a plugin
    // must check before calling): another plugin's policy, e.g. the rollout over a model the
    // trainer just wrote, as a behaviour for collect() (policy iteration). Its options are
    // checked as --policy-opt's; throws std::invalid_argument with a one-line reason.
    virtual PolicyPtr create_policy(const std::string& spec, const PolicyConfig& config) = 0;
};

// The key a host sets in the trainer's PolicyConfig to say which TrainerHost it offers: "2"
// has create_policy; absent, the first version.
inline constexpr const char* kHostApiKey = "host_api";

}  // namespace seqalloc

extern "C" {
#define SEQALLOC_TRAINER_API_VERSION 1u

typedef struct seqalloc_trainer_v1 {
    std::uint32_t api_version;  // SEQALLOC_TRAINER_API_VERSION
    std::uint32_t struct_size;  // sizeof(seqalloc_trainer_v1)
    // Trains and writes the model to out_path. Returns 0, or nonzero with a one-line
    // reason in err (2: bad input or options, 1: internal failure). Never throws.
    int (*train)(seqalloc::TrainerHost* host, const seqalloc::PolicyConfig* config,
                 const char* out_path, char* err, std::size_t err_len);
} seqalloc_trainer_v1;
}
