// core/runtime/experience.hpp — host side of training: simulate with a behaviour policy and
// turn every decision into an SMDP transition (seqalloc/trainer.hpp, docs/dqn.md).
//
//   ExperienceCollector c(def, train_seed);
//   std::vector<Transition> out;
//   c.collect(greedy, encoder, 10000, 0.25, out);   // training runs 2^63, 2^63+1, ...
//
// Rewards (§IV-C) per time step: 1 per segment moved (credited in the step the hop
// ends) and 1 per task unit worked (one unit per step of work, credited in the steps
// the robot worked — known to the host, never to the policy). Waiting, paused or
// holding steps earn 0. A transition of robot i runs from its decision to its next
// decision; the realised load enters only through those rewards.
//
// Runs use the scenario's communication (ideal unless `comm` says otherwise); with a
// protocol, actions that did not arrive are estimated by the behaviour unrecorded.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/runtime/host_impl.hpp"
#include "seqalloc/trainer.hpp"

namespace seqalloc {

inline constexpr std::uint64_t kEvalRunBase = kTrainingRunBase + (1ULL << 62);

class ExperienceCollector {
public:
    // Training runs are (train_seed, kTrainingRunBase + i), i = 0, 1, ...
    ExperienceCollector(const ScenarioDef& def, std::uint64_t train_seed);

    CollectStats collect(Policy& behaviour, const StateEncoder& encoder, std::size_t tuples,
                         double gamma, std::vector<Transition>& out);
    // Runs only (no transitions), always the same `runs` runs kEvalRunBase + i (common
    // random numbers between calls), a range no collection run and no `seqalloc run` uses.
    CollectStats evaluate(Policy& behaviour, int runs);

    // One run, appending its transitions; returns the run's completion (steps), or -1.
    double run_one(Policy& behaviour, const StateEncoder& encoder, std::uint64_t run, double gamma,
                   std::vector<Transition>& out);

    std::uint64_t seed() const noexcept { return seed_; }
    // The host of the collection runs (RunContext::host): it creates the policies a trainer asks
    // for (TrainerHost::create_policy).
    const KernelHost& host() const noexcept { return host_; }
    // Every run number simulated so far (collect and evaluate), in order: all are training-stream
    // runs of seed(), >= kTrainingRunBase, so none is a run `seqalloc run` can give (< 2^62).
    const std::vector<std::uint64_t>& simulated() const noexcept { return simulated_; }
    // The trainer's stream (TrainerHost::training_rng): (train_seed, 0, training), one-way
    // (core/kernel/policy_streams.hpp) like every stream a plugin receives.
    Rng training_rng() const { return policy_stream(seed_, 0, Purpose::training); }

private:
    ScenarioDef def_;
    std::uint64_t seed_;
    std::uint64_t next_run_ = kTrainingRunBase;
    std::vector<std::uint64_t> simulated_;
    KernelHost
        host_;  // RunContext::host of every run (the rollout builds its sandboxes through it)
};

// A TrainerHost without a database or a terminal: collects with ExperienceCollector,
// uses the plugin at `baseline_plugin` (e.g. greedy) as the baseline, keeps the model
// header it is told, prints nothing. For tests, benchmarks and embedding.
class LocalTrainerHost final : public TrainerHost {
public:
    LocalTrainerHost(const ScenarioDef& def, const std::string& baseline_plugin);
    ~LocalTrainerHost() override;

    const ScenarioInfo& scenario() const override { return info_; }
    Rng training_rng() const override { return collector_.training_rng(); }
    Policy& baseline() override { return *baseline_; }
    CollectStats collect(Policy& b, const StateEncoder& e, std::size_t n, double g,
                         std::vector<Transition>& out) override {
        return collector_.collect(b, e, n, g, out);
    }
    CollectStats evaluate(Policy& b, int runs) override { return collector_.evaluate(b, runs); }
    void progress(std::int64_t, std::int64_t, double) override {}
    void log(const std::string&) override {}
    void model_info(const std::string& header) override { header_ = header; }
    PolicyPtr create_policy(const std::string& spec, const PolicyConfig& config) override {
        return collector_.host().create_policy(spec, config);
    }
    const std::string& model_header() const noexcept { return header_; }
    const ExperienceCollector& collector() const noexcept { return collector_; }

private:
    ExperienceCollector collector_;
    ScenarioInfo info_;
    PolicyPtr baseline_;
    std::string header_;
};

}  // namespace seqalloc
