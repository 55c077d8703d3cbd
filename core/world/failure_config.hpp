// core/world/failure_config.hpp — robot failures: the scenario keys and the plan the kernel runs.
//
// Four scenario keys (rows of scenario_table(), docs/model.md "Robot failures"):
//   mtbf = 400            each robot's lifetime is exponential with this mean (time steps);
//                         0 = no drawn failures (the default)
//   failures = 120:3, 400:1   scripted failures, time:robot (time steps, robot id); none = off
//   repair = 50           a failed robot rejoins where it stopped this long after (0 = never)
//   failure_work = lost   the work done on a task when its robot fails: lost | kept
// A scenario without failures (mtbf = 0, failures = none) runs exactly as before: the kernel
// schedules nothing, draws nothing, and its identity (params(), hash) omits the four keys.
//
//   FailureConfig cfg;  cfg.scripted = "120:3, 400:1";
//   const FailurePlan plan = make_plan(cfg, /*robots=*/5);   // throws InputError
#pragma once
#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/key_table.hpp"
#include "seqalloc/types.hpp"

namespace seqalloc {

enum class FailureWork : std::uint8_t { lost = 0, kept = 1 };

constexpr const char* to_string(FailureWork w) noexcept {
    return w == FailureWork::kept ? "kept" : "lost";
}
inline constexpr FailureWork kFailureWorks[] = {FailureWork::lost, FailureWork::kept};
constexpr std::span<const FailureWork> all_values(FailureWork) noexcept {
    return kFailureWorks;
}

// Every input below keeps the clock exact: at most 10^9 time steps = 10^12 ticks.
inline constexpr double kMaxFailureSteps = 1e9;
inline constexpr std::size_t kMaxScriptedFailures = 100000;

struct FailureConfig {
    double mtbf = 0;                       // mtbf: mean lifetime, time steps; 0 = none drawn
    std::string scripted = "none";         // failures: "T:R, T:R, ..." or none
    double repair = 0;                     // repair: time steps until a failed robot rejoins
    FailureWork work = FailureWork::lost;  // failure_work
    bool on() const noexcept { return mtbf > 0 || scripted != "none"; }
};

struct ScriptedFailure {
    Tick at = 0;
    int robot = 0;
};

// What the kernel runs (Simulation: RunSetup::failures), parsed and checked once per scenario.
struct FailurePlan {
    double mtbf_ticks = 0;                  // 0: no drawn lifetimes
    Tick repair_ticks = 0;                  // 0: never repaired
    bool keep_work = false;                 // failure_work = kept
    std::vector<ScriptedFailure> scripted;  // in the order written (ties at one tick keep it)
    bool on() const noexcept { return mtbf_ticks > 0 || !scripted.empty(); }
};

inline Tick failure_steps_to_ticks(double steps) noexcept {
    return static_cast<Tick>(std::llround(steps * static_cast<double>(kTicksPerStep)));
}

// Parses `failures` for `robots` robots: "none", or time:robot pairs separated by ',' or ';'
// (in a campaign file a comma separates the values of a sweep, so one list there is written
// with ';': `failures = none, 100:0; 300:2`), with a time in [0, 10^9] time steps and a robot
// id in [0, robots - 1]. Throws InputError naming the key and the entry.
inline std::vector<ScriptedFailure> parse_scripted_failures(std::string_view text, int robots) {
    std::vector<ScriptedFailure> out;
    if (text == "none") return out;
    auto trim = [](std::string_view s) {
        while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
        while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
        return s;
    };
    auto bad = [&](std::string_view entry, std::string_view what) {
        return InputError(fmt::format("failures = {}: entry '{}' {}", keys::escaped(text, 80),
                                      keys::escaped(entry, 40), what));
    };
    std::string_view rest = text;
    for (;;) {
        const std::size_t comma = rest.find_first_of(",;");
        const std::string_view entry = trim(rest.substr(0, comma));
        const std::size_t colon = entry.find(':');
        if (colon == std::string_view::npos)
            throw bad(entry, "must be time:robot (time steps : robot id), or the whole value none");
        double t = 0;
        long long r = 0;
        if (keys::parse_real_text(trim(entry.substr(0, colon)), t) != keys::Parsed::ok ||
            !(t >= 0 && t <= kMaxFailureSteps))
            throw bad(entry, "must have a time in [0, 1e+09] time steps");
        if (keys::parse_integer_text(trim(entry.substr(colon + 1)), r) != keys::Parsed::ok ||
            r < 0 || r >= robots)
            throw bad(entry, fmt::format("must have a robot id in [0, {}]", robots - 1));
        if (out.size() == kMaxScriptedFailures)
            throw bad(entry,
                      fmt::format("is one too many: at most {} entries", kMaxScriptedFailures));
        out.push_back({failure_steps_to_ticks(t), static_cast<int>(r)});
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 1);
    }
    return out;
}

inline FailurePlan make_plan(const FailureConfig& c, int robots) {
    FailurePlan p;
    p.mtbf_ticks = c.mtbf * static_cast<double>(kTicksPerStep);
    p.repair_ticks = failure_steps_to_ticks(c.repair);
    p.keep_work = c.work == FailureWork::kept;
    p.scripted = parse_scripted_failures(c.scripted, robots);
    return p;
}

}  // namespace seqalloc
