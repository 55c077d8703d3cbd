// tests/sim_helpers.hpp — policies, runs and checks shared by the kernel tests.
#pragma once
#include <unistd.h>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/connected_components.hpp>
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <seqalloc/host.hpp>
#include <seqalloc/policy.hpp>
#include <string>
#include <vector>

#include "core/kernel/simulation.hpp"
#include "core/runtime/batch_runner.hpp"
#include "core/runtime/host_impl.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "core/runtime/run_setup.hpp"

namespace seqalloc::test {

// Proposes a few random actions, many of them invalid, to exercise the engine's checks.
class RandomPolicy final : public Policy {
public:
    void begin_run(const RunContext& ctx) override { rng_ = ctx.rng; }
    void rank(const Observation& obs, ActionList& out) override {
        const int n = 1 + static_cast<int>(rng_.below(3));
        for (int i = 0; i < n; ++i)
            out.push_back(
                {static_cast<int>(rng_.below(static_cast<std::uint64_t>(obs.reach()) + 2)),
                 rng_.bernoulli(0.6)});
    }

private:
    Rng rng_;
};

inline PolicyLibrary& greedy_library() {
    static PolicyLibrary lib =
        PolicyLibrary::open(std::string(SEQALLOC_TEST_PLUGIN_DIR) + "/seqalloc_greedy.so");
    return lib;
}

inline PolicyLibrary& rollout_library() {
    // The rollout loads its base by name through the host: look in the build's plugin folder
    // first (ctest sets SEQALLOC_PLUGIN_PATH to it; a test binary run by hand may not).
    static const bool env = [] {
        std::string path = SEQALLOC_TEST_PLUGIN_DIR;
        if (const char* old = std::getenv("SEQALLOC_PLUGIN_PATH")) path += std::string(":") + old;
        return setenv("SEQALLOC_PLUGIN_PATH", path.c_str(), 1) == 0;
    }();
    (void)env;
    static PolicyLibrary lib =
        PolicyLibrary::open(std::string(SEQALLOC_TEST_PLUGIN_DIR) + "/seqalloc_rollout.so");
    return lib;
}

// What a robot deciding in `sim` now would see (self = robot 0, nobody decided before it).
inline Observation observe(const Simulation& sim) {
    Observation o;
    o.scenario = &sim.info();
    o.now = sim.now();
    o.robots = sim.robots();
    o.tasks = sim.tasks();
    return o;
}

// Passes rank() on without the batch entry (rank_batch false): Host::advance_all then
// advances its sandboxes one by one.
class Unbatched final : public Policy {
public:
    explicit Unbatched(Policy& p) : p_(p) {}
    void begin_run(const RunContext& ctx) override { p_.begin_run(ctx); }
    void rank(const Observation& obs, ActionList& out) override { p_.rank(obs, out); }

private:
    Policy& p_;
};

// A rollout decision's trials on `sim` now: `samples` sampled worlds (drawn from Rng(seed)),
// each cloned once per candidate move of robot 0 (forward 0..k, refused ones left as they are).
inline std::vector<std::unique_ptr<Sandbox>> rollout_trials(const Host& host, const Simulation& sim,
                                                            int samples, std::uint64_t seed) {
    Observation obs = observe(sim);
    Rng rng(seed);
    std::vector<std::unique_ptr<Sandbox>> out;
    for (int j = 0; j < samples; ++j) {
        const auto world = host.make_sandbox(obs, rng);
        for (int c = 0; c <= sim.info().reach; ++c) {
            out.push_back(world->clone());
            (void)out.back()->force(0, Action{c, c % 2 == 1});
        }
    }
    return out;
}

// rewards and end times of advancing `trials` with host.advance_all.
inline std::vector<double> advance_all(const Host& host,
                                       std::vector<std::unique_ptr<Sandbox>>& trials, Policy& base,
                                       double steps) {
    std::vector<Sandbox*> boxes;
    for (auto& t : trials) boxes.push_back(t.get());
    std::vector<double> r(trials.size());
    host.advance_all(boxes, base, steps, r);
    for (auto& t : trials) r.push_back(t->now_steps());
    return r;
}

// Run `run` of `def` (streams of (def.seed, run), its communication and failures) on `field`
// with the context a batch run gets (a host).
inline RunResult run_with(const ScenarioDef& def, const TaskField& field, Policy& policy,
                          std::uint64_t run, EventObserver* obs) {
    Simulation sim(def.info());
    const KernelHost host;
    const RunContext ctx = sim.start(field, run_setup(def, run, {.host = &host}));
    return sim.run(policy, ctx, obs);
}

// A setup as `s` without any failure plan (RunSetup::failures null, the kernel's own default):
// for the tests that a plan that is off runs as no plan at all. No other site makes one.
struct WithoutPlan final : RunSetup {
    explicit WithoutPlan(const RunSetup& s) : RunSetup(s) { failures = nullptr; }
};

// A file `name` in <temp>/seqalloc_test_<suite>_<pid> (the folder made when missing).
inline std::string temp_file(const std::string& suite, const std::string& name) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                      ("seqalloc_test_" + suite + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return (dir / name).string();
}

// Policy options from key = value pairs.
inline PolicyConfig opts(std::initializer_list<std::pair<const std::string, std::string>> kv) {
    PolicyConfig c;
    c.values = kv;
    return c;
}

// Every job of a BatchRunner with `threads` workers, in job order.
inline std::vector<JobResult> run_jobs(std::vector<ScenarioDef> scenarios,
                                       std::vector<PolicySpec> policies, int threads,
                                       const std::vector<Job>& jobs) {
    BatchRunner runner(std::move(scenarios), std::move(policies), threads);
    std::vector<JobResult> out;
    runner.run(jobs, [&](const JobResult& r) { out.push_back(r); });
    return out;
}

// Runs `jobs` with 1 and with 2 worker threads; requires the same runs (status ok, trace hash,
// completion time) job by job, and returns the one-thread results.
inline std::vector<JobResult> same_across_threads(std::vector<ScenarioDef> scenarios,
                                                  const PolicySpec& spec,
                                                  const std::vector<Job>& jobs) {
    const auto one = run_jobs(scenarios, {spec}, 1, jobs);
    const auto two = run_jobs(scenarios, {spec}, 2, jobs);
    REQUIRE(one.size() == jobs.size());
    REQUIRE(two.size() == jobs.size());
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        INFO("job " << i);
        REQUIRE(one[i].result.status == RunStatus::ok);
        REQUIRE(one[i].result.trace_hash == two[i].result.trace_hash);
        REQUIRE(one[i].result.completion_steps == two[i].result.completion_steps);
    }
    return one;
}

// Records every decision of a run, and the first time a task in [from, ∞) completes.
class DecisionLog final : public EventObserver {
public:
    explicit DecisionLog(int from) : from_(from) {}
    struct Rec {
        Tick t;
        int robot;
        Action a;
        bool operator==(const Rec&) const = default;
    };
    void on_event(const Simulation& sim, const Event& e) override {
        if (e.type == EventType::task_complete && e.arg >= from_ && first_changed < 0)
            first_changed = sim.now();
    }
    void on_decision(const Simulation& sim, int robot, const Action& a) override {
        recs.push_back({sim.now(), robot, a});
    }
    // The decisions taken before time `until`.
    std::vector<Rec> before(Tick until) const {
        std::vector<Rec> out;
        for (const auto& r : recs)
            if (r.t < until) out.push_back(r);
        return out;
    }
    std::vector<Rec> recs;
    Tick first_changed = -1;

private:
    int from_;
};

// Are these positions one connected chain when robots within k segments are linked?
// Checked with Boost.Graph, independently of the kernel's own sorted-gap rule.
inline bool connected_within(const std::vector<int>& pos, int k) {
    using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS>;
    Graph g(pos.size());
    for (std::size_t i = 0; i < pos.size(); ++i)
        for (std::size_t j = i + 1; j < pos.size(); ++j)
            if (std::abs(pos[i] - pos[j]) <= k) boost::add_edge(i, j, g);
    std::vector<int> comp(pos.size());
    return boost::connected_components(g, comp.data()) == 1;
}

// Checks the kernel's invariants after every event.
class InvariantChecker final : public EventObserver {
public:
    void on_event(const Simulation& sim, const Event& e) override {
        ++events;
        REQUIRE(e.time >= last_time_);
        last_time_ = e.time;
        const auto& robots = sim.robots();
        if (last_pos_.empty()) {
            last_pos_.assign(robots.size(), 0);
            last_commit_.assign(robots.size(), 0);
            completions.assign(static_cast<std::size_t>(sim.info().segments) + 1, 0);
        }
        std::vector<int> pos, commit;
        for (const auto& r : robots) {
            const auto i = static_cast<std::size_t>(r.id);
            REQUIRE(r.position >= last_pos_[i]);  // forward only
            REQUIRE(r.hop_target >= last_commit_[i]);
            REQUIRE(r.hop_target >= r.position);
            REQUIRE(r.hop_target <= r.position + 1);  // one hop at a time
            REQUIRE(r.position <= sim.info().segments);
            last_pos_[i] = r.position;
            last_commit_[i] = r.hop_target;
            pos.push_back(r.position);
            commit.push_back(r.hop_target);
            // A paused robot is blocked unless its wake-up is already queued for this tick.
            if (r.activity == Activity::paused && !sim.resume_pending(r.id))
                REQUIRE_FALSE(sim.can_stand(r.id, r.position + 1));
        }
        REQUIRE(connected_within(pos, sim.info().reach));
        REQUIRE(connected_within(commit, sim.info().reach));
        if (e.type == EventType::task_complete) {
            const auto seg = static_cast<std::size_t>(e.arg);
            const auto& t = sim.tasks()[seg];
            REQUIRE(t.status == TaskStatus::done);
            REQUIRE(t.holder == e.robot);
            REQUIRE(robots[static_cast<std::size_t>(e.robot)].position ==
                    e.arg);                  // done on its own segment
            REQUIRE(completions[seg] == 0);  // exactly once
            ++completions[seg];
        }
    }
    void on_decision(const Simulation& sim, int robot, const Action& a) override {
        (void)sim, (void)robot, (void)a;
        ++decisions;
    }
    void finish(const Simulation& sim) const {
        for (int s = 1; s <= sim.info().segments; ++s)
            REQUIRE(completions[static_cast<std::size_t>(s)] == 1);
        for (const auto& r : sim.robots()) REQUIRE(r.position == sim.info().segments);
    }

    std::vector<int> completions;
    long events = 0, decisions = 0;

private:
    Tick last_time_ = 0;
    std::vector<int> last_pos_, last_commit_;
};

}  // namespace seqalloc::test
