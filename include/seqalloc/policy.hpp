// seqalloc/policy.hpp — the interface an allocation policy implements, and its plugin entry.
//
// A policy is a class derived from seqalloc::Policy, built into a shared library with
// one exported entry point. The shape of every plugin (examples/lazy_policy/lazy.cpp is a
// complete one, docs/plugins.md walks through it):
//
//   class Mine final : public seqalloc::Policy {
//   public:
//       static constexpr seqalloc::Option kOptions[] = {...};  // what --policy-opt accepts
//       explicit Mine(const seqalloc::PolicyConfig& config);    // values already checked
//       void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override;
//   };
//   SEQALLOC_POLICY_PLUGIN(Mine, "mine", "1.0.0")
//
// and in CMake: seqalloc_add_policy(mine SOURCES mine.cpp). What the macro builds (the C
// descriptor behind the one exported symbol) is in seqalloc/plugin_abi.hpp, included at the end.
#pragma once
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

#include "seqalloc/action.hpp"
#include "seqalloc/observation.hpp"
#include "seqalloc/random.hpp"

namespace seqalloc {

class Host;  // services the kernel offers to policies (seqalloc/host.hpp)

// Thrown by a policy's begin_run or rank when it cannot go on because of what it was given (a
// user's Python code raised, returned something that is not a list of actions): the host stops
// the runs, prints the message as one line and exits 2 (bad input), not 1 (internal failure).
class __attribute__((visibility("default"))) PolicyError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// One option a policy accepts. A plugin lists them in `static constexpr Option kOptions[]`
// of its policy class; the host checks every `--policy-opt key=value` (or `policy.key = value`
// in a campaign) against that list before it creates the policy, refuses unknown keys and
// out-of-range values with exit 2, and fills in the defaults, so a policy reads values that
// are already valid and sees every option that has a default.
enum class OptionType : std::uint32_t {
    integer = 0,  // an integer in [lo, hi], as a scenario key takes one ("+3", not "2.0")
    real = 1,     // a finite number in [lo, hi] (open ends by the flags), as a scenario key
    boolean = 2,  // 0, 1, true or false; read with PolicyConfig::boolean
    text = 3,     // any text
    path = 4,     // a file the policy reads (the host refuses a FIFO, folder, device)
    choice = 5,   // one of `choices`, separated by '|'
    forward = 6,  // `name` is "P.*" or "*": these keys go to the policy named by option `choices`
};

inline constexpr std::uint32_t kOptionRun = 1;       // read by the policy (seqalloc run, campaigns)
inline constexpr std::uint32_t kOptionTrain = 2;     // read by the trainer (seqalloc train)
inline constexpr std::uint32_t kOptionLowOpen = 4;   // the range excludes lo
inline constexpr std::uint32_t kOptionHighOpen = 8;  // the range excludes hi

// Part of the plugin ABI (the descriptor points to an array of these): never reorder.
struct Option {
    const char* name = nullptr;
    OptionType type = OptionType::text;
    const char* fallback = nullptr;  // the default as text; nullptr: unset unless given
    double lo = 0, hi = 0;           // range of integer and real options
    const char* choices = nullptr;  // choice: "a|b|c"; forward: the option naming the target policy
    const char* help = "";
    std::uint32_t flags = kOptionRun;
};

// Options given to a policy, already checked against its declared Options (defaults filled).
class PolicyConfig {
public:
    std::map<std::string, std::string> values;

    bool has(const std::string& key) const { return values.count(key) != 0; }
    std::string get(const std::string& key, const std::string& fallback = {}) const {
        auto it = values.find(key);
        return it == values.end() ? fallback : it->second;
    }
    double get_double(const std::string& key, double fallback) const {
        auto it = values.find(key);
        return it == values.end() ? fallback : parse_double(key, it->second);
    }
    int get_int(const std::string& key, int fallback) const {
        const double v = get_double(key, fallback);
        if (v != static_cast<double>(static_cast<int>(v)))
            throw std::invalid_argument("policy option " + key + " must be a whole number");
        return static_cast<int>(v);
    }
    bool get_bool(const std::string& key, bool fallback) const {
        auto it = values.find(key);
        if (it == values.end()) return fallback;
        if (it->second == "1" || it->second == "true") return true;
        if (it->second == "0" || it->second == "false") return false;
        throw std::invalid_argument("policy option " + key + " must be 0, 1, true or false");
    }
    // The value of an option with a declared default (the host filled it in); throws
    // std::invalid_argument when the option has no default and was not given.
    const std::string& text(const std::string& key) const { return at(key); }
    double real(const std::string& key) const { return parse_double(key, at(key)); }
    int integer(const std::string& key) const { return (void)at(key), get_int(key, 0); }
    bool boolean(const std::string& key) const { return (void)at(key), get_bool(key, false); }

private:
    const std::string& at(const std::string& key) const {
        auto it = values.find(key);
        if (it == values.end())
            throw std::invalid_argument("policy option " + key + " is not set (declare a default)");
        return it->second;
    }
    static double parse_double(const std::string& key, const std::string& text) {
        // strtod, not stod: a subnormal value (4.9e-324) is a number; an overflow is not.
        errno = 0;
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool overflow = errno == ERANGE && std::fabs(v) == HUGE_VAL;
        if (text.empty() || end != text.c_str() + text.size() || overflow)
            throw std::invalid_argument("policy option " + key + " = '" + text +
                                        "' is not a number");
        return v;
    }
};

// Adds the declared default of every option used by `use` that `config` does not set: the
// host does this before it creates a policy or calls a trainer; a trainer entry called
// directly (tests) may do it again, it changes nothing the second time.
inline void fill_defaults(std::span<const Option> declared, PolicyConfig& config,
                          std::uint32_t use) {
    for (const Option& o : declared)
        if ((o.flags & use) && o.type != OptionType::forward && o.fallback && !config.has(o.name))
            config.values[o.name] = o.fallback;
}

// What a policy may ask of the run's decision rounds (RunContext::rounds), in begin_run.
class RoundControl {
public:
    // Partition every decision round into groups (§V-B, Fig. 14): each deciding robot is in
    // the policy improvement group with probability p0 (drawn from the run's own `partition`
    // stream), else in the policy maintain group; every improving robot joins the group of
    // the maintaining robot before it (rear first). A robot then learns, besides the state,
    // the actions of its own group's earlier robots and those of every earlier maintaining
    // robot (they follow the base policy, which every robot knows), never those of the
    // improving robots of earlier groups (they decide at the same time).
    // Observation::group and ::maintain tell the decider where it stands. For the run only.
    virtual void partition(double p0) = 0;
    virtual ~RoundControl() = default;
};

// Given to a policy at the start of every run: streams of its own, never the keys of the
// world's streams (the task loads and leaks cannot be regenerated from anything here).
struct RunContext {
    const ScenarioInfo* scenario = nullptr;
    Rng rng;                     // exploration / tie-breaking, this run's own stream
    Rng sampling_rng;            // lookahead sampling of unknown loads (sandboxes), this run's own
    const Host* host = nullptr;  // kernel services (sandbox simulation, other policies)
    // Appended: the run's decision rounds (null in a sandbox and for hosts that offer none).
    RoundControl* rounds = nullptr;
};

class Policy {
public:
    virtual ~Policy() = default;
    // Called before each run; a policy instance is reused for many runs on one thread.
    virtual void begin_run(const RunContext& ctx) { (void)ctx; }
    // Append actions to `out`, best first. The engine takes the first valid one; when
    // none is valid the robot holds for one time step.
    virtual void rank(const Observation& obs, ActionList& out) = 0;
    // Optional batch entry (docs/plugins.md): rank obs[i] into out[i] (empty on entry) for
    // every i, exactly as rank() would, and return true; or return false (the default) and
    // leave out alone: the caller then calls rank() once per observation, in its own order.
    // Returning true promises that rank() is a function of the Observation and of begin_run's
    // context alone (no draw from RunContext::rng, nothing carried between calls), so a caller
    // may group and reorder the decisions of many sandboxes (Host::advance_all). Called with no
    // observations it only says whether it offers the entry.
    virtual bool rank_batch(std::span<const Observation* const> obs, std::span<ActionList> out) {
        (void)obs, (void)out;
        return false;
    }
    // Optional value entry (docs/plugins.md): set `v` to the policy's estimate of the reward
    // (§IV-C units: task units worked plus segments moved) robot obs.self gathers from the
    // observed state on, when it acts by this policy, and return true; or return false (the
    // default: no estimate). A function of the Observation alone. The rollout's terminal value
    // V(s^{t+m}) (eq. 15) is the sum of it over the robots of a sandbox (Sandbox::value).
    virtual bool value(const Observation& obs, double& v) {
        (void)obs, (void)v;
        return false;
    }
};

// Writes `what` into a host's error buffer of err_len bytes, always terminated: what a
// plugin entry point (create, train) uses to report why it failed. Never throws.
inline void report_error(char* err, std::size_t err_len, const char* what) noexcept {
    if (!err || err_len == 0) return;
    std::strncpy(err, what ? what : "unknown error", err_len - 1);
    err[err_len - 1] = '\0';
}

// A policy instance created by a plugin, destroyed by the same plugin.
struct PolicyDeleter {
    void (*destroy)(Policy*) = nullptr;
    void operator()(Policy* p) const noexcept {
        if (p && destroy) destroy(p);
    }
};
using PolicyPtr = std::unique_ptr<Policy, PolicyDeleter>;

}  // namespace seqalloc

// The binary interface behind SEQALLOC_POLICY_PLUGIN, included here: a plugin includes
// policy.hpp (or host.hpp, trainer.hpp) and never plugin_abi.hpp by hand.
#include "seqalloc/plugin_abi.hpp"
