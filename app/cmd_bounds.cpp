// seqalloc bounds — the three lower bounds of a scenario, and the proven bound of one run.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/cli.hpp"
#include "app/rounding.hpp"
#include "core/config/scenario_io.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/kernel/task_field.hpp"

namespace seqalloc::cli {

namespace {

// Why the failure bound is not a number (docs/model.md, "A bound with failures"); "" when it is.
std::string failure_note(const ScenarioDef& def, double bound) {
    if (std::isinf(bound)) return "the expected robot-time never covers the work";
    if (!std::isnan(bound)) return "";
    if (def.failure.mtbf > 0 && def.failure.repair > 0 && def.failure.scripted != "none")
        return "not derived for mtbf, scripted failures and repair together";
    return "more than 2000 expected failures per robot: not computed";
}

std::string failure_line(const ScenarioDef& def, double bound) {
    const std::string what =
        fmt::format("mtbf = {}, failures = {}, repair = {}", keys::num(def.failure.mtbf),
                    def.failure.scripted, keys::num(def.failure.repair));
    const std::string value = std::isfinite(bound) ? fmt::format("{:.1f}", tenths(bound))
                              : std::isinf(bound)  ? "inf"
                                                   : "n/a";
    const std::string note = failure_note(def, bound);
    return fmt::format("  failure expected    {:>8}   ({}{}{})\n", value, what,
                       note.empty() ? "" : "; ", note);
}

// --run N: the proven bound of run N's pipeline (none without --run); N in `run`.
std::optional<InstanceBound> run_bound(const po::variables_map& vm, const ScenarioDef& def,
                                       std::uint64_t& run) {
    if (!vm.count("run")) return std::nullopt;
    run = static_cast<std::uint64_t>(
        parse_integer("run", vm["run"].as<std::string>(), 0, (1LL << 62)));
    if (def.failure.on())
        throw InputError(
            "--run: the proven bound needs a scenario without robot failures (mtbf = 0, "
            "failures = none)");
    TaskField field;
    field.generate(def.info(), def.seed, run);
    return instance_bound(def.info(), field.load);
}

}  // namespace

int cmd_bounds(const std::vector<std::string>& args) {
    po::options_description desc("bounds options");
    add_scenario_options(desc);
    desc.add_options()("run", po::value<std::string>(),
                       "also the proven bound of run N's pipeline (its realised loads, the streams "
                       "of --seed and N), as stored with the run: lower_bound `instance`")(
        "json", "print one JSON object");
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm, "seqalloc bounds --scenario FILE [--robots N] [--run N] [--json]",
            "Prints the ideal bound (eq. 2), the greedy bound (eq. 3 with xi from eq. 4) and the\n"
            "DQN bound (eq. 13 with xi from eq. 14), in time steps. Eq. (3) is computed with n_r "
            "in\n"
            "the denominator, as the paper's printed figures require (docs/model.md). With robot\n"
            "failures (mtbf, failures) also the expected-value bound with failures, eq. (2) with\n"
            "the expected robot-time available (docs/model.md, \"A bound with failures\").\n"
            "With --run N, the proven bound of that run's pipeline and its three parts (work,\n"
            "chain, split; docs/model.md, \"A bound for every run\"); none with robot failures."))
        return kExitOk;
    const ScenarioDef def = scenario_from(vm);
    std::uint64_t run = 0;
    const std::optional<InstanceBound> inst = run_bound(vm, def, run);

    const bool failures = def.failure.on();
    const LowerBounds b = lower_bounds(def.info(), def.failure_plan());  // off: eqs. (2)-(14)
    if (vm.count("json")) {
        nlohmann::json j = {{"scenario", def.name},
                            {"robots", def.model.robots},
                            {"segments", def.model.segments},
                            {"reach", def.reach()}};
        for_each_bound(b, [&](const char* name, auto value) { j[name] = value; });
        if (failures) {
            // null when not finite, with the reason in failure_note
            j["failure"] = std::isfinite(b.failure) ? nlohmann::json(b.failure) : nlohmann::json();
            const std::string note = failure_note(def, b.failure);
            if (!note.empty()) j["failure_note"] = note;
        }
        if (inst)
            j["instance"] = {{"run", run},
                             {"value", inst->value},
                             {"work", inst->work},
                             {"chain", inst->chain},
                             {"split", inst->split}};
        print_json(j);
        return kExitOk;
    }
    std::cout << fmt::format(
                     "{}: {} segments, k = {}, {} robots; {} high-load and {} low-load tasks\n",
                     def.name, def.model.segments, def.reach(), def.model.robots, b.high_tasks,
                     b.low_tasks)
              << fmt::format("  E(sum m_i)          {:8.1f}\n", tenths(b.expected_load))
              << fmt::format("  ideal   eq. (2)     {:8.1f}\n", tenths(b.ideal))
              << fmt::format("  greedy  eq. (3)     {:8.1f}   (xi = {:.1f}, eq. 4)\n",
                             tenths(b.greedy), tenths(b.xi_greedy))
              << fmt::format("  dqn     eq. (13)    {:8.1f}   (xi = {:.1f}, eq. 14)\n",
                             tenths(b.dqn), tenths(b.xi_dqn));
    if (failures) std::cout << failure_line(def, b.failure);
    if (inst)
        std::cout << fmt::format(
            "  instance  run {}   {:8.1f}   (proven for this pipeline: work {:.1f}, chain {:.1f}, "
            "split {:.1f})\n",
            run, tenths(inst->value), tenths(inst->work), tenths(inst->chain), tenths(inst->split));
    return kExitOk;
}

}  // namespace seqalloc::cli
