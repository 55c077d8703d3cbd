// The DQN plugin end to end: loading, no peeking at hidden loads, more robots than it
// was trained with, deterministic training through the trainer entry point.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/config/scenario.hpp"
#include "core/config/sha256.hpp"
#include "core/kernel/simulation.hpp"
#include "core/kernel/task_field.hpp"
#include "core/runtime/batch_runner.hpp"
#include "core/runtime/experience.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "dqn_helpers.hpp"
#include "model.hpp"
#include "seqalloc/fig7_state.hpp"
#include "seqalloc/trainer.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

std::string temp_path(const std::string& name) {
    return temp_file("dqn", name);
}

std::string write_random_model(const std::string& name, std::uint64_t seed, int k = 4) {
    return test::write_random_model(temp_path(name), seed, k, {128, 64, 32, 32});
}

PolicyPtr dqn_policy(const std::string& model) {
    static const PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_DQN_PLUGIN);
    PolicyConfig c;
    c.values["model"] = model;
    return lib.create(c);
}

std::string train_once(const std::string& out, std::uint64_t seed, const char* preset = "paper",
                       const char* experiences = "600", const char* updates = "300") {
    ScenarioDef def = default_scenario();
    def.seed = seed;
    LocalTrainerHost host(def, SEQALLOC_GREEDY_PLUGIN);
    const PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_DQN_PLUGIN);
    REQUIRE(lib.plugin().trainer != nullptr);
    PolicyConfig cfg;
    cfg.values = {{"experiences", experiences}, {"updates", updates}, {"preset", preset}};
    if (std::string(preset) == "iterated")
        cfg.values.insert({{"rounds", "1"}, {"round_tuples", "600"}, {"eval_runs", "1"}});
    char err[256] = {0};
    const int rc = lib.plugin().trainer->train(&host, &cfg, out.c_str(), err, sizeof err);
    INFO(err);
    REQUIRE(rc == 0);
    CHECK(host.model_header().find("tuples=") != std::string::npos);
    return sha256_file_hex(out);
}
}  // namespace

TEST_CASE(
    "the DQN never sees hidden loads: fields differing only in unfinished loads give the same "
    "choices",
    "[dqn][policy]") {
    const std::string model = write_random_model("peek.dqn", 42);
    const ScenarioDef def = default_scenario();
    const ScenarioInfo info = def.info();
    TaskField a;
    a.generate(info, def.seed, 3);
    TaskField b = a;
    const int from = 20;  // every task from segment 20 on
    for (std::size_t s = from; s < b.load.size(); ++s)
        b.load[s] += static_cast<std::int32_t>(1 + s % 7);
    auto run = [&](const TaskField& f) {
        PolicyPtr p = dqn_policy(model);
        DecisionLog rec(from);
        run_with(def, f, *p, 3, &rec);
        return rec;
    };
    const DecisionLog ra = run(a), rb = run(b);
    REQUIRE(ra.first_changed > 0);
    const Tick until = std::min(ra.first_changed, rb.first_changed);
    const auto da = ra.before(until), db = rb.before(until);
    INFO("decisions before the first changed task completes: " << da.size());
    CHECK(da.size() >= 20);
    CHECK(da == db);
    CHECK(ra.recs != rb.recs);  // afterwards the loads do matter (they are observed when done)
}

TEST_CASE(
    "the encoder follows Fig. 7: 3k+4 values, missing neighbours, assigned tasks, end of pipeline",
    "[dqn][policy]") {
    ScenarioInfo info;
    info.segments = 10;
    info.reach = 2;
    std::vector<RobotView> robots(2);
    robots[0] = {0, 9, 9, 9, -1, Activity::deciding, 0};
    robots[1] = {1, 7, 7, 7, 8, Activity::working, 0};
    std::vector<TaskView> tasks(11);
    tasks[0].status = TaskStatus::done;
    tasks[8].status = TaskStatus::assigned;
    tasks[7].status = TaskStatus::done;
    Observation obs;
    obs.scenario = &info;
    obs.self = 0;
    obs.robots = robots;
    obs.tasks = tasks;
    dqn::Fig7Encoder enc(2, 25.0);
    REQUIRE(enc.size() == 10);
    float x[10];
    enc.encode(obs, x);
    CHECK(x[0] == Approx(-2.5));  // no second robot behind: -(2k+1)/k
    CHECK(x[1] == Approx(-1.0));  // robot 1 two segments behind
    CHECK(x[2] == Approx(2.5));   // nobody ahead
    CHECK(x[3] == Approx(2.5));
    CHECK(x[4] == Approx(0.0));                            // segment 7: done
    CHECK(x[5] == Approx(-info.expected_load(8) / 25.0));  // segment 8: assigned, unfinished
    CHECK(x[6] == Approx(info.expected_load(9) / 25.0));   // my own segment: free
    CHECK(x[7] == Approx(info.expected_load(10) / 25.0));  // segment 10 (high load)
    CHECK(x[8] == Approx(-2.0));                           // beyond the end
    CHECK(x[9] == Approx(-2.0));
}

TEST_CASE("a 5-robot model runs with 7 and 9 robots; a model for another k is refused",
          "[dqn][policy]") {
    // A short training (about a second) on case 1 with 5 robots.
    const std::string model = temp_path("robots.dqn");
    train_once(model, 1, "paper", "3000", "3000");
    for (int robots : {5, 7, 9}) {
        ScenarioDef def = default_scenario();
        def.model.robots = robots;
        PolicyPtr p = dqn_policy(model);
        const RunResult r = simulate_one(def, *p, 0);
        INFO(robots << " robots, status " << to_string(r.status));
        CHECK(r.status == RunStatus::ok);
        CHECK(r.tasks_done == def.model.segments);
    }
    ScenarioDef other = default_scenario();
    other.comm_range = 18;  // k = 6
    PolicyPtr p = dqn_policy(model);
    CHECK_THROWS_WITH(simulate_one(other, *p, 0), Catch::Contains("trained for k"));
    std::string bytes;
    {
        std::ifstream in(model, std::ios::binary);
        std::ostringstream ss;
        ss << in.rdbuf();
        bytes = ss.str();
    }
    const std::string corrupt = temp_path("corrupt.dqn");
    {
        std::ofstream out(corrupt, std::ios::binary);
        out << bytes.substr(0, bytes.size() / 2);
    }
    CHECK_THROWS_AS(dqn_policy(corrupt), PluginError);
    CHECK_THROWS_WITH(dqn_policy(corrupt), Catch::Contains("corrupt or truncated"));
    CHECK_THROWS_WITH(dqn_policy(temp_path("missing.dqn")), Catch::Contains("cannot open"));
}

TEST_CASE("training with a fixed seed is deterministic", "[dqn][train]") {
    const std::string h1 = train_once(temp_path("t1.dqn"), 5);
    const std::string h2 = train_once(temp_path("t2.dqn"), 5);
    CHECK(h1 == h2);
    const std::string h3 = train_once(temp_path("t3.dqn"), 6);
    CHECK(h3 != h1);
    const std::string i1 = train_once(temp_path("i1.dqn"), 5, "iterated");
    const std::string i2 = train_once(temp_path("i2.dqn"), 5, "iterated");
    CHECK(i1 == i2);
}

TEST_CASE("collected transitions carry the reward of section IV-C", "[dqn][train]") {
    ScenarioDef def = default_scenario();
    ExperienceCollector c(def, 1);
    PolicyPtr g = greedy_library().create({});
    dqn::Fig7Encoder enc(def.reach(), 25.0);
    std::vector<Transition> ts;
    const double completion = c.run_one(*g, enc, kTrainingRunBase, 0.25, ts);
    REQUIRE(completion > 0);
    TaskField f;
    f.generate(def.info(), 1, kTrainingRunBase);
    double total = 0;
    int terminal = 0;
    for (const auto& t : ts) {
        total += t.reward;
        terminal += t.terminal;
        CHECK(t.reward <= t.duration + 1e-9);  // at most one unit per step
        CHECK(t.reward_disc <= t.reward + 1e-9);
        CHECK(t.run == kTrainingRunBase);
        CHECK(t.state.size() == 16);
    }
    // Every task unit and every segment of every robot is rewarded exactly once.
    CHECK(total == Approx(static_cast<double>(f.total()) + def.model.robots * def.model.segments));
    CHECK(terminal == def.model.robots);
}

TEST_CASE("the DQN's batch entry (memoised, forward_many) gives the results of rank() one by one",
          "[dqn][policy]") {
    const std::string model = write_random_model("batch.dqn", 17);
    const ScenarioDef def = default_scenario();
    const ScenarioInfo info = def.info();
    TaskField field;
    field.generate(info, def.seed, 2);
    const KernelHost host;
    PolicyPtr batched = dqn_policy(model), single = dqn_policy(model);
    REQUIRE(batched->rank_batch({}, {}));
    Unbatched plain(*single);
    for (Tick at : {Tick{0}, 150 * kTicksPerStep, 400 * kTicksPerStep}) {
        Simulation sim(info);
        sim.start(field, run_setup(def, 2));
        auto g = greedy_library().create({});
        sim.advance(*g, at);
        for (double steps : {4.0, 32.0, 1e12}) {
            INFO("at " << at << " steps " << steps);
            auto a = rollout_trials(host, sim, 4, 3), b = rollout_trials(host, sim, 4, 3);
            CHECK(advance_all(host, a, *batched, steps) == advance_all(host, b, plain, steps));
        }
    }
    // With exploration the policy draws from its rng: no batch entry, rank() one by one.
    PolicyConfig c;
    c.values = {{"model", model}, {"epsilon", "0.1"}};
    static const PolicyLibrary lib = PolicyLibrary::open(SEQALLOC_DQN_PLUGIN);
    CHECK_FALSE(lib.create(c)->rank_batch({}, {}));
}
