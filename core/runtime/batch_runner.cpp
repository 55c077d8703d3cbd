#include "core/runtime/batch_runner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "core/kernel/lower_bounds.hpp"
#include "core/runtime/host_impl.hpp"
#include "core/runtime/run_setup.hpp"

namespace seqalloc {

namespace {

// The per-thread state: a simulation per scenario and a policy instance per policy,
// created on first use and reused for every later run.
class Worker {
public:
    Worker(const std::vector<ScenarioDef>& scenarios, const std::vector<PolicySpec>& policies,
           int decision_threads = 1)
        : host_(decision_threads),
          scenarios_(scenarios),
          policies_(policies),
          sims_(scenarios.size()),
          instances_(policies.size()),
          estimators_(policies.size()) {}

    JobResult run(const Job& job) {
        const ScenarioDef& def = scenarios_[static_cast<std::size_t>(job.scenario)];
        auto& sim = sims_[static_cast<std::size_t>(job.scenario)];
        if (!sim) {
            infos_.resize(scenarios_.size());
            infos_[static_cast<std::size_t>(job.scenario)] = def.info();
            sim = std::make_unique<Simulation>(infos_[static_cast<std::size_t>(job.scenario)]);
        }
        auto& pol = instances_[static_cast<std::size_t>(job.policy)];
        if (!pol) {
            const PolicySpec& spec = policies_[static_cast<std::size_t>(job.policy)];
            pol = spec.library->create(spec.config);
        }
        const auto t0 = std::chrono::steady_clock::now();
        field_.generate(sim->info(), def.seed, job.run_number);
        const RunStart setup = run_setup(def, job.run_number,
                                         {.host = &host_, .estimator = estimator(job.policy, def)});
        const RunContext ctx = sim->start(field_, setup);
        JobResult out;
        out.job = job;
        try {
            out.result = sim->run(*pol, ctx);
        } catch (const std::exception& e) {
            throw PluginError(
                fmt::format("policy '{}' failed in run {}: {}",
                            policies_[static_cast<std::size_t>(job.policy)].library->name(),
                            job.run_number, e.what()));
        }
        out.wall_time_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!setup.plan().on()) out.instance_bound = instance_bound(sim->info(), field_.load).value;
        return out;
    }

private:
    // With a protocol, a second instance estimates missing actions, so the live one (and
    // anything recording its decisions) sees only the decisions of the robot it serves.
    Policy* estimator(int policy, const ScenarioDef& def) {
        if (def.comm.mode == comm::CommMode::ideal) return nullptr;
        auto& est = estimators_[static_cast<std::size_t>(policy)];
        const PolicySpec& spec = policies_[static_cast<std::size_t>(policy)];
        if (!est) est = spec.library->create(spec.config);
        return est.get();
    }

    KernelHost host_;  // first: the policies below may hold on to it
    const std::vector<ScenarioDef>& scenarios_;
    const std::vector<PolicySpec>& policies_;
    std::vector<ScenarioInfo> infos_;
    std::vector<std::unique_ptr<Simulation>> sims_;
    std::vector<PolicyPtr> instances_;
    std::vector<PolicyPtr> estimators_;
    TaskField field_;
};

// threads = 0: every job on the calling thread, in order.
void run_here(Worker& w, std::size_t n, const std::function<Job(std::size_t)>& job,
              const std::function<void(const JobResult&)>& sink,
              const std::function<void(std::size_t, std::size_t)>& progress) {
    for (std::size_t i = 0; i < n; ++i) {
        sink(w.run(job(i)));
        if (progress) progress(i + 1, n);
    }
}

}  // namespace

BatchRunner::BatchRunner(std::vector<ScenarioDef> scenarios, std::vector<PolicySpec> policies,
                         int threads)
    : scenarios_(std::move(scenarios)),
      policies_(std::move(policies)),
      threads_(threads < 0 ? 0 : threads) {}

void BatchRunner::run(const std::vector<Job>& jobs,
                      const std::function<void(const JobResult&)>& sink,
                      const std::function<void(std::size_t, std::size_t)>& progress) {
    run(
        jobs.size(), [&](std::size_t i) { return jobs[i]; }, sink, progress);
}

namespace {
// Worker threads for n jobs, and the threads each run's decisions get: those no worker can
// use (fewer jobs than threads) go to the decisions of each run (Host::threads: the rollout
// spreads a decision's sandboxes over them).
std::pair<std::size_t, int> split_threads(int threads, std::size_t n) {
    const std::size_t workers = std::max<std::size_t>(1, std::min<std::size_t>(threads, n));
    return {workers, static_cast<int>(static_cast<std::size_t>(threads) / workers)};
}
}  // namespace

void BatchRunner::run(std::size_t n, const std::function<Job(std::size_t)>& job,
                      const std::function<void(const JobResult&)>& sink,
                      const std::function<void(std::size_t, std::size_t)>& progress) {
    if (threads_ == 0) {
        Worker w(scenarios_, policies_);
        run_here(w, n, job, sink, progress);
        return;
    }
    // A window of slots: worker may claim job i only while i < delivered + window, so
    // memory stays bounded however many jobs there are.
    const std::size_t window = 4096;
    std::vector<std::optional<JobResult>> slots(window);
    std::mutex mu;
    std::condition_variable slot_ready, slot_free;
    std::size_t next_claim = 0, delivered = 0;
    bool stop = false;
    std::exception_ptr failure;

    const auto [workers, decision_threads] = split_threads(threads_, n);
    auto work = [&] {
        try {
            Worker w(scenarios_, policies_, decision_threads);
            for (;;) {
                std::size_t i;
                Job next;
                {
                    std::unique_lock lock(mu);
                    slot_free.wait(lock, [&] {
                        return stop || next_claim >= n || next_claim < delivered + window;
                    });
                    if (stop || next_claim >= n) return;
                    i = next_claim++;
                    next = job(i);
                }
                JobResult r = w.run(next);
                {
                    std::lock_guard lock(mu);
                    slots[i % window] = std::move(r);
                }
                slot_ready.notify_all();
            }
        } catch (...) {
            std::lock_guard lock(mu);
            if (!failure) failure = std::current_exception();
            stop = true;
            slot_ready.notify_all();
            slot_free.notify_all();
        }
    };
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < workers; ++t) pool.emplace_back(work);

    std::exception_ptr sink_failure;
    try {
        while (delivered < n) {
            JobResult r;
            {
                std::unique_lock lock(mu);
                slot_ready.wait(lock,
                                [&] { return stop || slots[delivered % window].has_value(); });
                if (!slots[delivered % window].has_value()) break;  // stopped by a failure
                r = std::move(*slots[delivered % window]);
                slots[delivered % window].reset();
                ++delivered;
            }
            slot_free.notify_all();
            sink(r);
            if (progress) progress(delivered, n);
        }
    } catch (...) {
        sink_failure = std::current_exception();
    }
    {
        std::lock_guard lock(mu);
        stop = true;
    }
    slot_free.notify_all();
    for (auto& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
    if (sink_failure) std::rethrow_exception(sink_failure);
}

void probe_policy(const PolicySpec& spec, const ScenarioDef& def) {
    const PolicyPtr policy = spec.library->create(spec.config);
    const ScenarioInfo info = def.info();
    Simulation sim(info);
    TaskField field;
    field.generate(info, def.seed, 0);
    const KernelHost host;
    policy->begin_run(sim.start(field, run_setup(def, 0, {.host = &host})));
}

RunResult simulate_one(const ScenarioDef& def, Policy& policy, std::uint64_t run_number,
                       EventObserver* observer) {
    const ScenarioInfo info = def.info();
    Simulation sim(info);
    TaskField field;
    field.generate(info, def.seed, run_number);
    const KernelHost host;
    const RunContext ctx = sim.start(field, run_setup(def, run_number, {.host = &host}));
    return sim.run(policy, ctx, observer);
}

}  // namespace seqalloc
