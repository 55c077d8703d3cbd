// plugins/dqn/dqn_policy.hpp — the DQN policy of §IV-A/§IV-C (docs/dqn.md): the options of the
// policy and of its trainer, and the policy's class. dqn.cpp is the policy and the plugin's
// entry; train.cpp the offline trainer, whose behaviour policies are DqnPolicy too.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <seqalloc/fig7_state.hpp>
#include <seqalloc/policy.hpp>
#include <span>
#include <string>
#include <vector>

#include "model.hpp"
#include "qcache.hpp"

namespace seqalloc::dqn {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline constexpr std::uint32_t kTrain = kOptionTrain;

// Options of the policy (seqalloc run) and of its trainer (seqalloc train; docs/dqn.md).
// Defaults that depend on the preset are left unset here and chosen in config_from.
inline constexpr Option kDqnOptions[] = {
    {.name = "model",
     .type = OptionType::path,
     .help = "the trained model file (required; --model FILE)"},
    {.name = "epsilon",
     .type = OptionType::real,
     .fallback = "0",
     .lo = 0,
     .hi = 1,
     .help = "probability of a uniformly random action order (exploration)"},
    {.name = "preset",
     .type = OptionType::choice,
     .fallback = "robust",
     .choices = "robust|paper|iterated|value",
     .help = "robust: iterated with gamma 0.75, 50 selection runs, one improve round "
             "(docs/dqn.md); paper: greedy tuples, offline "
             "training (§IV-D); iterated: then epsilon-greedy rounds; value: a state-value "
             "network of greedy (the rollout's value=FILE)",
     .flags = kTrain},
    {.name = "experiences",
     .type = OptionType::integer,
     .fallback = "10000",
     .lo = 1,
     .hi = 1e8,
     .help = "greedy tuples collected first (§IV-D: 10,000)",
     .flags = kTrain},
    {.name = "updates",
     .type = OptionType::integer,
     .lo = 0,
     .hi = 1e9,
     .help = "minibatch updates in all (default 20000; iterated and robust: 40000)",
     .flags = kTrain},
    {.name = "batch",
     .type = OptionType::integer,
     .fallback = "64",
     .lo = 1,
     .hi = 65536,
     .help = "minibatch size",
     .flags = kTrain},
    {.name = "target_every",
     .type = OptionType::integer,
     .fallback = "10",
     .lo = 1,
     .hi = 1e9,
     .help = "updates between target network copies (§IV-D)",
     .flags = kTrain},
    {.name = "rounds",
     .type = OptionType::integer,
     .lo = 0,
     .hi = 1000,
     .help = "epsilon-greedy collection rounds (default 0; iterated: 6)",
     .flags = kTrain},
    {.name = "round_tuples",
     .type = OptionType::integer,
     .lo = 1,
     .hi = 1e8,
     .help = "tuples collected per round (default 10000; robust: as many as experiences)",
     .flags = kTrain},
    {.name = "buffer",
     .type = OptionType::integer,
     .fallback = "1000000",
     .lo = 1,
     .hi = 1e9,
     .help = "replay capacity (oldest tuples dropped first)",
     .flags = kTrain},
    {.name = "eval_runs",
     .type = OptionType::integer,
     .lo = 0,
     .hi = 100000,
     .help = "keep the best network by mean completion on this many runs (default 0; iterated: 10; "
             "robust: 50)",
     .flags = kTrain},
    {.name = "gamma",
     .type = OptionType::real,
     .lo = 0,
     .hi = 1,
     .help = "discount (§IV-D: 0.25, the default of paper, iterated and value; robust: 0.75)",
     .flags = kTrain | kOptionHighOpen},
    {.name = "discount",
     .type = OptionType::choice,
     .fallback = "decision",
     .choices = "decision|smdp",
     .help = "decision: y = R + gamma Q'; smdp: y = R_disc + gamma^tau Q'",
     .flags = kTrain},
    {.name = "nstep",
     .type = OptionType::integer,
     .fallback = "1",
     .lo = 1,
     .hi = 64,
     .help = "n-step returns: bootstrap after n of the robot's own decisions (1: one-step)",
     .flags = kTrain},
    {.name = "init",
     .type = OptionType::path,
     .help = "start from this model's network (fine-tuning; policy iteration: the previous "
             "round's model, which selection also scores first)",
     .flags = kTrain},
    {.name = "parent_tuples",
     .type = OptionType::integer,
     .lo = 0,
     .hi = 1e8,
     .help = "with init: tuples collected with the init network (epsilon-greedy) and mixed with "
             "the new ones (default: as many as experiences)",
     .flags = kTrain},
    {.name = "margin",
     .type = OptionType::real,
     .fallback = "0",
     .lo = 0,
     .hi = 100,
     .help = "with --from-policy: DQfD's large-margin loss on the behaviour's tuples, this margin "
             "in Q units (0: none; policy iteration: the rollout's choices taught to the network)",
     .flags = kTrain},
    {.name = "improve",
     .type = OptionType::integer,
     .lo = 0,
     .hi = 16,
     .help = "policy-iteration rounds at the end of training: collect with the rollout over the "
             "network so far, learn its choices (margin loss), keep the best (default 0; robust: "
             "1)",
     .flags = kTrain},
    {.name = "improve_updates",
     .type = OptionType::integer,
     .lo = 0,
     .hi = 1e9,
     .help = "minibatch updates in each improve round (default: as many as updates)",
     .flags = kTrain},
    {.name = "improve_rollout",
     .type = OptionType::text,
     .fallback = "horizon=32 samples=4",
     .help = "the rollout's options in the improve rounds, K=V separated by spaces",
     .flags = kTrain},
    {.name = "lr",
     .type = OptionType::real,
     .fallback = "0.001",
     .lo = 0,
     .hi = kInf,
     .help = "Adam learning rate",
     .flags = kTrain | kOptionLowOpen},
    {.name = "epsilon",
     .type = OptionType::real,
     .fallback = "0.1",
     .lo = 0,
     .hi = 1,
     .help = "exploration of the collection rounds",
     .flags = kTrain},
    {.name = "reward_scale",
     .type = OptionType::real,
     .fallback = "0.1",
     .lo = -kInf,
     .hi = kInf,
     .help = "factor on the rewards of a minibatch",
     .flags = kTrain},
    {.name = "leak",
     .type = OptionType::real,
     .fallback = "0.01",
     .lo = 0,
     .hi = 1,
     .help = "leaky ReLU slope",
     .flags = kTrain | kOptionLowOpen | kOptionHighOpen},
    {.name = "hidden",
     .type = OptionType::text,
     .fallback = "128,64,32,32",
     .help = "hidden layer sizes",
     .flags = kTrain},
};

// Each free robot, rear first, encodes its Fig. 7 state, evaluates the network once and
// proposes all 2(k+1) actions by decreasing Q (dqn.cpp).
class DqnPolicy final : public Policy {
public:
    static constexpr const Option (&kOptions)[std::size(kDqnOptions)] = kDqnOptions;

    explicit DqnPolicy(const PolicyConfig& cfg);
    DqnPolicy(Model m, double epsilon);

    void begin_run(const RunContext& ctx) override;

    void rank(const Observation& obs, ActionList& out) override;

    // Without exploration rank() is a function of the Observation: the states of many
    // sandboxes are encoded together, those not remembered evaluated in one forward_many.
    bool rank_batch(std::span<const Observation* const> obs, std::span<ActionList> out) override;

    // The rollout's terminal value (docs/rollout.md): the network's max Q of the observed
    // robot's state, in the reward's units (Q is trained on rewards times reward_scale).
    bool value(const Observation& obs, double& v) override;

    const Model& model() const noexcept { return model_; }

private:
    std::string value_only() const;

    void setup();

    // The network's outputs for input x: remembered, or evaluated and remembered.
    const float* lookup(const float* x);

    // Stores input x's outputs q and their ranking (decreasing q, ties in index order).
    const float* remember(const float* x, std::uint64_t h, const float* q);

    // order_[0..n) by decreasing q, ties in index order: a stable insertion sort (the order
    // std::stable_sort gives, without its buffer: n = 2(k+1) is small).
    void sort_by(const float* q, int n) noexcept;

    // The actions in order_[0..n), as the engine should try them.
    void propose(const Observation& obs, int n, ActionList& out) const;

    Model model_;
    std::string what_;
    double epsilon_ = 0;
    double reward_scale_ = 0.1;
    Fig7Encoder enc_{4, 25.0};
    Vec x_;
    std::array<int, 256> order_{};
    Rng rng_;
    QCache cache_;
    Mat xs_, miss_x_;  // rank_batch scratch
    std::vector<const float*> qs_;
    std::vector<Eigen::Index> misses_;
};

}  // namespace seqalloc::dqn
