// Learning that improves (docs/dqn.md, docs/rollout.md): n-step training, value networks, the
// rollout's terminal value, and the stream keys training and selection may use.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <seqalloc/host.hpp>

#include "core/config/scenario.hpp"
#include "core/config/sha256.hpp"
#include "core/kernel/task_field.hpp"
#include "core/runtime/batch_runner.hpp"
#include "core/runtime/experience.hpp"
#include "core/runtime/host_impl.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "model.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

std::string temp_path(const std::string& name) {
    return temp_file("learning", name);
}

const PolicyLibrary& dqn_library() {
    (void)rollout_library();  // the plugin folder on SEQALLOC_PLUGIN_PATH: the trainer loads it
    static const PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_DQN_PLUGIN);
    return lib;
}

// Trains through the plugin's entry point; returns the model file's SHA-256.
std::string train(const ScenarioDef& def, const PolicyConfig& cfg, const std::string& out,
                  LocalTrainerHost* keep = nullptr) {
    LocalTrainerHost local(def, SEQALLOC_GREEDY_PLUGIN);
    LocalTrainerHost& host = keep ? *keep : local;
    PolicyConfig c = cfg;
    c.values[kHostApiKey] = "2";  // LocalTrainerHost has create_policy (the improve rounds)
    char err[256] = {0};
    const int rc = dqn_library().plugin().trainer->train(&host, &c, out.c_str(), err, sizeof err);
    INFO(err);
    REQUIRE(rc == 0);
    return sha256_file_hex(out);
}

ScenarioDef small_case1(int segments = 100) {
    ScenarioDef d = default_scenario();
    d.model.segments = segments;
    return d;
}

double mean_completion(const ScenarioDef& def, Policy& p, int runs) {
    double sum = 0;
    for (int r = 0; r < runs; ++r) {
        const RunResult res = simulate_one(def, p, static_cast<std::uint64_t>(r));
        REQUIRE(res.status == RunStatus::ok);
        sum += res.completion_steps;
    }
    return sum / runs;
}

// A value network of greedy (preset=value), trained once for the tests of this file.
const std::string& value_model() {
    static const std::string path = [] {
        const std::string p = temp_path("greedy.value");
        train(small_case1(),
              opts({{"preset", "value"}, {"experiences", "2000"}, {"updates", "1500"}}), p);
        return p;
    }();
    return path;
}
}  // namespace

TEST_CASE("n-step returns: nstep = 1 is the one-step trainer, more steps another network",
          "[learning]") {
    const ScenarioDef d = small_case1(60);
    const auto base = opts({{"preset", "paper"}, {"experiences", "600"}, {"updates", "300"}});
    auto with = [&](const char* k, const char* v) {
        PolicyConfig c = base;
        c.values[k] = v;
        return c;
    };
    const std::string plain = train(d, base, temp_path("plain.dqn"));
    CHECK(train(d, with("nstep", "1"), temp_path("n1.dqn")) == plain);  // the same file
    const std::string three = temp_path("n3.dqn");
    CHECK(train(d, with("nstep", "3"), three) != plain);
    CHECK(train(d, with("nstep", "3"), temp_path("n3b.dqn")) == sha256_file_hex(three));
    CHECK(dqn::load_model(three).header.at("nstep") == "3");
}

TEST_CASE("training and selection simulate training-stream runs only, never an evaluation run",
          "[learning]") {
    const ScenarioDef d = small_case1(60);
    LocalTrainerHost host(d, SEQALLOC_GREEDY_PLUGIN);
    train(d,
          opts({{"preset", "iterated"},
                {"experiences", "600"},
                {"updates", "300"},
                {"rounds", "2"},
                {"round_tuples", "300"},
                {"eval_runs", "3"}}),
          temp_path("keys.dqn"), &host);
    const std::vector<std::uint64_t>& runs = host.collector().simulated();
    std::size_t collected = 0, selection = 0;
    for (std::uint64_t r : runs) {
        REQUIRE(r >= kTrainingRunBase);  // `seqalloc run` refuses run numbers >= 2^62
        if (r >= kEvalRunBase) {
            CHECK(r < kEvalRunBase + 3);  // the same 3 held-out runs at every selection
            ++selection;
        } else {
            ++collected;
        }
    }
    CHECK(selection == 3 * 3);  // after the offline phase and after each of the 2 rounds
    CHECK(collected >= 3);
    // Collection runs are fresh every time: no run is collected twice.
    std::vector<std::uint64_t> c;
    for (std::uint64_t r : runs)
        if (r < kEvalRunBase) c.push_back(r);
    std::sort(c.begin(), c.end());
    CHECK(std::adjacent_find(c.begin(), c.end()) == c.end());
}

TEST_CASE("a value network has one output, gives a value and refuses to rank", "[learning]") {
    const dqn::Model m = dqn::load_model(value_model());
    CHECK(m.is_value());
    CHECK(m.net.outputs() == 1);
    PolicyPtr v = dqn_library().create(opts({{"model", value_model()}}));
    const ScenarioDef d = small_case1();
    CHECK_THROWS_WITH(simulate_one(d, *v, 0), Catch::Contains("is a value network"));
}

TEST_CASE("Sandbox::value: each robot at its next decision; the sum over robots; no value, false",
          "[learning]") {
    const ScenarioDef d = small_case1();
    const ScenarioInfo info = d.info();
    PolicyPtr greedy = greedy_library().create({});
    PolicyPtr v = dqn_library().create(opts({{"model", value_model()}}));
    // Sandboxes of the real run's decision states, half-way through.
    struct Probe final : public Policy {
        Policy* base = nullptr;
        Policy* value = nullptr;
        const Host* host = nullptr;
        Rng rng;
        int checked = 0;
        void begin_run(const RunContext& ctx) override {
            host = ctx.host;
            rng = ctx.sampling_rng;
        }
        void rank(const Observation& obs, ActionList& out) override {
            base->rank(obs, out);
            if (obs.now_steps() < 50 || checked >= 20) return;
            auto box = host->make_sandbox(obs, rng);
            double all = 0, sum = 0, none = 0;
            REQUIRE(box->value(*value, -1, all));
            for (const RobotView& r : obs.robots) {
                double one = 0;
                REQUIRE(box->value(*value, r.id, one));
                REQUIRE(std::isfinite(one));
                sum += one;
            }
            CHECK(all == Approx(sum).epsilon(1e-12));
            CHECK_FALSE(box->value(*base, -1, none));  // greedy has no value
            box->advance(*base, 1e9);
            REQUIRE(box->ended());
            double end = -1;
            CHECK(box->value(*value, -1, end));
            CHECK(end == 0);  // nothing left to gather
            ++checked;
        }
    } probe;
    probe.base = greedy.get();
    probe.value = v.get();
    TaskField f;
    f.generate(info, d.seed, 0);
    REQUIRE(run_with(d, f, probe, 0, nullptr).status == RunStatus::ok);
    CHECK(probe.checked == 20);
}

TEST_CASE("the rollout's terminal value: options, and terminal=zero is the rollout of before",
          "[learning]") {
    const ScenarioDef d = small_case1();
    auto run_of = [&](const PolicyConfig& c) {
        PolicyPtr p = rollout_library().create(c);
        return simulate_one(d, *p, 1);
    };
    const RunResult plain = run_of({});
    CHECK(run_of(opts({{"terminal", "zero"}})).trace_hash == plain.trace_hash);
    const RunResult valued = run_of(opts({{"value", value_model()}}));  // terminal=base implied
    REQUIRE(valued.status == RunStatus::ok);
    CHECK(valued.trace_hash != plain.trace_hash);
    CHECK(run_of(opts({{"value", value_model()}, {"terminal", "base"}})).trace_hash ==
          valued.trace_hash);
    CHECK_THROWS_WITH(run_of(opts({{"terminal", "base"}})), Catch::Contains("has no value"));
    CHECK_THROWS_WITH(
        rollout_library().create(opts({{"value", value_model()}, {"terminal", "zero"}})),
        Catch::Contains("needs terminal=base"));
    CHECK_THROWS_WITH(
        rollout_library().create(opts({{"terminal", "base"}, {"score", "completion"}})),
        Catch::Contains("needs score=reward"));
}

TEST_CASE(
    "the terminal value never reads hidden loads: choices match until a changed task "
    "completes",
    "[learning]") {
    const ScenarioDef d = small_case1(80);
    const ScenarioInfo info = d.info();
    const int from = 20;
    for (const char* of : {"decider", "all"}) {
        for (std::uint64_t run : {0ULL, 1ULL}) {
            TaskField a;
            a.generate(info, d.seed, run);
            TaskField b = a;
            for (int s = from; s <= info.segments; ++s)
                b.load[static_cast<std::size_t>(s)] += 1 + (s * 7) % 13;
            const PolicyConfig c = opts({{"value", value_model()}, {"terminal_of", of}});
            auto pa = rollout_library().create(c);
            auto pb = rollout_library().create(c);
            DecisionLog la(from), lb(from);
            REQUIRE(run_with(d, a, *pa, run, &la).status == RunStatus::ok);
            REQUIRE(run_with(d, b, *pb, run, &lb).status == RunStatus::ok);
            const Tick until = std::min(la.first_changed, lb.first_changed);
            REQUIRE(until > 0);
            const auto pre_a = la.before(until), pre_b = lb.before(until);
            INFO(of << " run " << run << ": " << pre_a.size() << " decisions before t = " << until);
            REQUIRE(pre_a.size() > 20);
            REQUIRE(pre_a == pre_b);
        }
    }
}

TEST_CASE("a short default training beats greedy on evaluation runs it never saw",
          "[learning][slow]") {
    // Fixed seed, about 5 s in a release build: 100 segments, the trainer's default preset
    // with fewer tuples and updates. The evaluation runs 0..29 are `seqalloc run` numbers,
    // disjoint from every training and selection run (>= 2^63).
    const ScenarioDef d = small_case1(100);
    const std::string model = temp_path("smoke.dqn");
    train(d,
          opts({{"experiences", "2000"},
                {"updates", "4000"},
                {"rounds", "2"},
                {"round_tuples", "1500"},
                {"eval_runs", "5"}}),
          model);
    PolicyPtr dqn = dqn_library().create(opts({{"model", model}}));
    PolicyPtr greedy = greedy_library().create({});
    const double g = mean_completion(d, *greedy, 30), q = mean_completion(d, *dqn, 30);
    WARN("smoke training: greedy " << g << ", dqn " << q << " on 30 evaluation runs");
    CHECK(q < g);
}

TEST_CASE(
    "fine-tuning: init starts from the parent, which selection scores first and keeps "
    "when nothing beats it",
    "[learning]") {
    const ScenarioDef d = small_case1(60);
    const std::string m0 = temp_path("parent.dqn");
    train(d, opts({{"preset", "paper"}, {"experiences", "600"}, {"updates", "300"}}), m0);
    const std::string m1 = temp_path("child.dqn");
    // No updates: every candidate is the parent's network; the first scored (the parent) stays.
    train(d,
          opts({{"preset", "iterated"},
                {"init", m0},
                {"experiences", "300"},
                {"parent_tuples", "300"},
                {"updates", "0"},
                {"rounds", "1"},
                {"round_tuples", "300"},
                {"eval_runs", "2"}}),
          m1);
    const dqn::Model parent = dqn::load_model(m0), child = dqn::load_model(m1);
    CHECK(child.header.at("kept") == "parent (init)");
    CHECK(child.header.at("init") == m0);
    CHECK(child.net.theta() == parent.net.theta());
    // With updates the child moves away from the parent (fine-tuned, not retrained).
    const std::string m2 = temp_path("child2.dqn");
    train(d, opts({{"preset", "paper"}, {"init", m0}, {"experiences", "300"}, {"updates", "50"}}),
          m2);
    const dqn::Model tuned = dqn::load_model(m2);
    CHECK(tuned.net.theta() != parent.net.theta());
    CHECK((tuned.net.theta() - parent.net.theta()).norm() < 0.5 * parent.net.theta().norm());
    // A parent of another kind or k is refused before any training.
    LocalTrainerHost host(d, SEQALLOC_GREEDY_PLUGIN);
    PolicyConfig bad = opts({{"preset", "paper"}, {"init", value_model()}});
    char err[256] = {0};
    CHECK(dqn_library().plugin().trainer->train(&host, &bad, temp_path("x.dqn").c_str(), err,
                                                sizeof err) == 2);
    CHECK(std::string(err).find("is a value network") != std::string::npos);
    const std::string junk = temp_path("junk.dqn");
    std::ofstream(junk) << "not a model";
    for (const auto& [cfg, says] : std::vector<std::pair<PolicyConfig, std::string>>{
             {opts({{"preset", "paper"}, {"init", junk}}), "dqn.init = " + junk + ": "},
             {opts({{"preset", "paper"}, {"init", "a\nb"}}), "without line breaks"},
             {opts({{"preset", "paper"}, {"margin", "1"}}), "dqn.margin: needs demonstrations"},
             {opts({{"improve", "1"}, {"improve_rollout", "horizon"}, {kHostApiKey, "2"}}),
              "K=V items"},
             {opts({{"improve", "1"}, {"improve_rollout", "bogus=1"}, {kHostApiKey, "2"}}),
              "dqn.bogus: unknown"},
             {opts({{"improve", "1"}, {"improve_rollout", "base=greedy"}, {kHostApiKey, "2"}}),
              "base is set by the trainer"},
             {opts({{"improve", "1"},
                    {"improve_rollout", "value=/nonexistent"},
                    {kHostApiKey, "2"}}),
              "value = /nonexistent: cannot open"},
             {opts({{"improve", "1"}}), "this host cannot create the rollout"}}) {
        char e2[256] = {0};
        CHECK(dqn_library().plugin().trainer->train(&host, &cfg, temp_path("y.dqn").c_str(), e2,
                                                    sizeof e2) == 2);
        INFO(e2);
        CHECK(std::string(e2).find(says) != std::string::npos);
    }
    // The default preset on a host without create_policy: no improve round, one log line.
    PolicyConfig old_host = opts(
        {{"experiences", "300"}, {"updates", "50"}, {"round_tuples", "300"}, {"eval_runs", "1"}});
    char e3[256] = {0};
    const std::string m3 = temp_path("old_host.dqn");
    REQUIRE(dqn_library().plugin().trainer->train(&host, &old_host, m3.c_str(), e3, sizeof e3) ==
            0);
    CHECK(dqn::load_model(m3).header.count("improve") == 0);
    CHECK(!std::filesystem::exists(m3 + ".improve"));
}
