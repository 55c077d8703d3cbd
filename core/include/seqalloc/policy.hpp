// seqalloc/policy.hpp — the interface an allocation policy implements, and its plugin entry.
//
// A policy is a class derived from seqalloc::Policy, built into a shared library with
// one exported entry point. The smallest complete plugin:
//
//   #include <seqalloc/policy.hpp>
//   class Lazy final : public seqalloc::Policy {
//   public:
//       explicit Lazy(const seqalloc::PolicyConfig&) {}
//       void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override {
//           out.push_back({.forward = 0, .take_task = true});   // my own segment's task
//           out.push_back({.forward = obs.reach(), .take_task = false});
//       }
//   };
//   SEQALLOC_POLICY_PLUGIN(Lazy, "lazy", "1.0.0")
//
// and in CMake: seqalloc_add_policy(lazy SOURCES lazy.cpp)
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <map>
#include <stdexcept>
#include <string>

#include "seqalloc/action.hpp"
#include "seqalloc/observation.hpp"
#include "seqalloc/random.hpp"

namespace seqalloc {

class Host;  // services the kernel offers to policies (seqalloc/host.hpp)

// Options given to a policy on the command line (`--policy-opt key=value`) or in a campaign.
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
        if (it == values.end()) return fallback;
        std::size_t used = 0;
        double v = 0;
        try {
            v = std::stod(it->second, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used != it->second.size())
            throw std::invalid_argument("policy option " + key + " = '" + it->second + "' is not a number");
        return v;
    }
    int get_int(const std::string& key, int fallback) const {
        const double v = get_double(key, fallback);
        if (v != static_cast<double>(static_cast<int>(v)))
            throw std::invalid_argument("policy option " + key + " must be a whole number");
        return static_cast<int>(v);
    }
};

// Given to a policy at the start of every run.
struct RunContext {
    const ScenarioInfo* scenario = nullptr;
    std::uint64_t seed = 0;
    std::uint64_t run_number = 0;
    Rng rng;                      // this run's Purpose::policy stream
    const Host* host = nullptr;   // kernel services (sandbox simulation, other policies)
};

class Policy {
public:
    virtual ~Policy() = default;
    // Called before each run; a policy instance is reused for many runs on one thread.
    virtual void begin_run(const RunContext& ctx) { (void)ctx; }
    // Append actions to `out`, best first. The engine takes the first valid one; when
    // none is valid the robot holds for one time step.
    virtual void rank(const Observation& obs, ActionList& out) = 0;
};

}  // namespace seqalloc

// ---- The plugin ABI: a plain C struct behind one versioned extern "C" symbol. ----
extern "C" {

#define SEQALLOC_POLICY_API_VERSION 1u
#define SEQALLOC_POLICY_ENTRY "seqalloc_policy_entry_v1"

struct seqalloc_trainer_v1;  // optional training entry (seqalloc/trainer.hpp)

typedef struct seqalloc_policy_plugin_v1 {
    std::uint32_t api_version;  // SEQALLOC_POLICY_API_VERSION the plugin was built against
    std::uint32_t struct_size;  // sizeof(seqalloc_policy_plugin_v1), so fields can be appended
    const char* name;
    const char* version;
    // Returns nullptr and writes a one-line reason into err on failure; never throws.
    seqalloc::Policy* (*create)(const seqalloc::PolicyConfig* config, char* err, std::size_t err_len);
    void (*destroy)(seqalloc::Policy* policy);
    const seqalloc_trainer_v1* trainer;  // nullptr when the policy does not learn
} seqalloc_policy_plugin_v1;

typedef const seqalloc_policy_plugin_v1* (*seqalloc_policy_entry_fn)(void);
}

namespace seqalloc::detail {
// Copies an error message into the host's buffer of err_len bytes, always terminated.
inline void copy_error(char* err, std::size_t err_len, const char* what) noexcept {
    std::strncpy(err, what, err_len - 1);
    err[err_len - 1] = '\0';
}
template <class P>
Policy* create_policy(const PolicyConfig* config, char* err, std::size_t err_len) noexcept {
    try {
        return new P(*config);
    } catch (const std::exception& e) {
        copy_error(err, err_len, e.what());
    } catch (...) {
        copy_error(err, err_len, "unknown exception");
    }
    return nullptr;
}
template <class P>
void destroy_policy(Policy* p) noexcept {
    delete static_cast<P*>(p);
}
}  // namespace seqalloc::detail

#define SEQALLOC_POLICY_PLUGIN_WITH_TRAINER(Class, Name, Version, TrainerPtr)                      \
    extern "C" __attribute__((visibility("default"))) const seqalloc_policy_plugin_v1*               \
    seqalloc_policy_entry_v1(void) {                                                                \
        static const seqalloc_policy_plugin_v1 plugin = {                                           \
            SEQALLOC_POLICY_API_VERSION, sizeof(seqalloc_policy_plugin_v1), Name, Version,          \
            &seqalloc::detail::create_policy<Class>, &seqalloc::detail::destroy_policy<Class>,      \
            TrainerPtr};                                                                            \
        return &plugin;                                                                             \
    }

#define SEQALLOC_POLICY_PLUGIN(Class, Name, Version) \
    SEQALLOC_POLICY_PLUGIN_WITH_TRAINER(Class, Name, Version, nullptr)
