// Partitioned decision rounds and the partitioned rollout (§V-B, Fig. 14; docs/rollout.md):
// groups formed as the paper says, what a robot of a group may know, the two limits p0 = 0
// and p0 = 1, the local sandbox, determinism.
#include <catch2/catch.hpp>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/base/streams.hpp"
#include "core/config/scenario.hpp"
#include "core/kernel/policy_streams.hpp"
#include "core/world/comm/chain_protocol.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;
using namespace seqalloc::test;

namespace {

// Greedy on a partitioned run, recording what every decider was told and saw.
class Recorder final : public Policy {
public:
    explicit Recorder(double p0) : p0_(p0) {}
    struct Seen {
        Tick now;
        int self, group;
        bool maintain;
        std::size_t earlier;
        std::vector<RobotView> robots;
        std::vector<TaskView> tasks;
    };
    void begin_run(const RunContext& ctx) override { ctx.rounds->partition(p0_); }
    void rank(const Observation& obs, ActionList& out) override {
        seen.push_back({obs.now,
                        obs.self,
                        obs.group,
                        obs.maintain,
                        obs.earlier.size(),
                        {obs.robots.begin(), obs.robots.end()},
                        {obs.tasks.begin(), obs.tasks.end()}});
        greedy_.rank(obs, out);
    }
    std::vector<Seen> seen;

private:
    double p0_;
    class : public Policy {
    public:
        void rank(const Observation& obs, ActionList& out) override {
            const int p = obs.position();
            for (int s : obs.free_tasks_within_reach()) {
                out.push_back({s - p, true});
                return;
            }
            if (p < obs.segments()) out.push_back({obs.last_in_reach() - p, false});
        }
    } greedy_;
};

ScenarioDef scenario(int robots, int segments) {
    ScenarioDef d = default_scenario();
    d.model.robots = robots;
    d.model.segments = segments;
    return d;
}

}  // namespace

TEST_CASE(
    "groups: one draw per decider from the partition stream; a maintaining robot opens a "
    "group, an improving one joins the group before it") {
    const ScenarioDef d = scenario(7, 120);
    const ScenarioInfo info = d.info();
    for (double p0 : {0.0, 0.3, 0.5, 1.0}) {
        TaskField field;
        field.generate(info, d.seed, 2);
        Recorder rec(p0);
        DecisionLog applied(std::numeric_limits<int>::max());
        const RunResult r = run_with(d, field, rec, 2, &applied);
        REQUIRE(r.status == RunStatus::ok);
        REQUIRE(applied.recs.size() == rec.seen.size());
        // Replay the draws: the deciders of one tick form one round, rear first.
        Rng draws = policy_stream(d.seed, 2, Purpose::partition);
        int rounds_with_groups = 0;
        for (std::size_t i = 0; i < rec.seen.size();) {
            std::size_t j = i;
            while (j < rec.seen.size() && rec.seen[j].now == rec.seen[i].now) ++j;
            int group = 0;
            for (std::size_t x = i; x < j; ++x) {
                const auto& s = rec.seen[x];
                const bool maintain = !draws.bernoulli(p0);
                if (x > i && maintain) ++group;
                INFO("p0 " << p0 << " decision " << x);
                REQUIRE(s.maintain == maintain);
                REQUIRE(s.group == group);
                // It knows the actions of its own group, of every earlier maintaining robot
                // and of every robot that took a task (the task status is global).
                std::size_t known = 0;
                for (std::size_t y = i; y < x; ++y)
                    known += rec.seen[y].group == group || rec.seen[y].maintain ||
                                     applied.recs[y].a.take_task
                                 ? 1
                                 : 0;
                REQUIRE(s.earlier == known);
            }
            rounds_with_groups += group > 0 ? 1 : 0;
            i = j;
        }
        if (p0 == 0.5) CHECK(rounds_with_groups > 0);
        if (p0 == 1.0) CHECK(rounds_with_groups == 0);
    }
}

TEST_CASE(
    "an improving robot of a later group sees earlier groups' improving robots as they "
    "were before the round, unless they took a task (global task information)") {
    const ScenarioDef d = scenario(9, 150);
    const ScenarioInfo info = d.info();
    TaskField field;
    field.generate(info, d.seed, 0);
    Recorder rec(0.5);
    DecisionLog applied(std::numeric_limits<int>::max());
    const RunResult r = run_with(d, field, rec, 0, &applied);
    REQUIRE(r.status == RunStatus::ok);
    REQUIRE(applied.recs.size() == rec.seen.size());  // one applied action per decision
    int checked = 0, claims = 0;
    for (std::size_t i = 0; i < rec.seen.size();) {
        std::size_t j = i;
        while (j < rec.seen.size() && rec.seen[j].now == rec.seen[i].now) ++j;
        for (std::size_t x = i; x < j; ++x)
            for (std::size_t y = i; y < x; ++y) {
                const auto& me = rec.seen[x];
                const auto& other = rec.seen[y];
                if (other.group == me.group || other.maintain) continue;
                const RobotView& view = me.robots[static_cast<std::size_t>(other.self)];
                const RobotView& then = other.robots[static_cast<std::size_t>(other.self)];
                const Action& a = applied.recs[y].a;
                if (a.take_task) {  // known to all: the task is taken, the robot on its way
                    const int seg = then.position + a.forward;
                    REQUIRE(me.tasks[static_cast<std::size_t>(seg)].status != TaskStatus::free);
                    REQUIRE(view.task_segment == seg);
                    ++claims;
                    continue;
                }
                // Hidden: as it saw itself when it decided.
                REQUIRE(view.activity == Activity::deciding);
                REQUIRE(view.position == then.position);
                REQUIRE(view.action_target == then.action_target);
                REQUIRE(view.task_segment == then.task_segment);
                ++checked;
            }
        i = j;
    }
    CHECK(checked > 0);
    CHECK(claims > 0);
}

// (Under --comm chain p0 = 0 is not the base's run: a robot learns the states behind it from
// its group's action messages, and a group of one sends none; docs/rollout.md.)
TEST_CASE(
    "p0 = 0 (every robot maintains) is the base policy's run; p0 = 1 with full sandboxes "
    "is today's rollout") {
    for (const char* comm : {"ideal", "chain", "aloha"}) {
        ScenarioDef d = scenario(5, 60);
        REQUIRE(comm::set_key(d.comm, "comm", comm));
        auto greedy = greedy_library().create({});
        auto none = rollout_library().create(opts({{"partition", "groups"}, {"p0", "0"}}));
        auto plain = rollout_library().create({});
        auto all = rollout_library().create(
            opts({{"partition", "groups"}, {"p0", "1"}, {"sandbox", "full"}}));
        for (std::uint64_t run = 0; run < 3; ++run) {
            INFO(comm << " run " << run);
            const RunResult g = simulate_one(d, *greedy, run);
            const RunResult n = simulate_one(d, *none, run);
            REQUIRE(g.status == RunStatus::ok);
            if (std::string(comm) != "chain") {
                CHECK(n.trace_hash == g.trace_hash);
                CHECK(n.completion_steps == g.completion_steps);
            }
            const RunResult p = simulate_one(d, *plain, run);
            const RunResult a = simulate_one(d, *all, run);
            CHECK(a.trace_hash == p.trace_hash);
        }
    }
}

TEST_CASE(
    "partitioned runs keep the kernel's invariants under every comm mode, and p0 changes "
    "them") {
    for (const char* comm : {"ideal", "chain", "aloha"}) {
        ScenarioDef d = scenario(8, 100);
        REQUIRE(comm::set_key(d.comm, "comm", comm));
        REQUIRE(comm::set_key(d.comm, "loss_rate", "0.2"));
        REQUIRE(comm::set_key(d.comm, "loss_model", "bernoulli"));
        std::map<std::string, std::uint64_t> hashes;
        for (const char* p0 : {"0.25", "0.75"}) {
            auto p = rollout_library().create(
                opts({{"partition", "groups"}, {"p0", p0}, {"horizon", "16"}}));
            const ScenarioInfo info = d.info();
            TaskField field;
            field.generate(info, d.seed, 1);
            Simulation sim(info);
            const KernelHost host;
            InvariantChecker inv;
            const RunContext ctx = sim.start(field, run_setup(d, 1, {.host = &host}));
            const RunResult r = sim.run(*p, ctx, &inv);
            INFO(comm << " p0 " << p0);
            REQUIRE(r.status == RunStatus::ok);
            REQUIRE(r.tasks_done == info.segments);
            hashes[p0] = r.trace_hash;
        }
        CHECK(hashes["0.25"] != hashes["0.75"]);
    }
}

TEST_CASE("comm: each group passes its actions on its own chain, all from the same tick",
          "[comm][chain]") {
    using namespace seqalloc::comm;
    CommConfig cfg;
    REQUIRE(set_key(cfg, "hop_delay", "0.01"));
    const std::vector<int> pos{0, 2, 4, 6, 8, 10, 12, 14};
    const std::vector<int> groups{0, 0, 0, 1, 1, 2, 2, 2};
    CommGraph g(pos, 4);
    Channel one_ch(cfg, 8, 1, 1), groups_ch(cfg, 8, 1, 1);
    const ChainRound one = run_chain_round({pos, {}, 1000, 5}, g, one_ch);
    ChainRequest req{pos, {}, 1000, 5};
    req.groups = groups;
    const ChainRound r = run_chain_round(req, g, groups_ch);
    // The leaders of groups 1 and 2 decide as soon as the states are in.
    CHECK(r.decide_at[3] == r.aggregation_done + 5);
    CHECK(r.decide_at[5] == r.aggregation_done + 5);
    CHECK(r.end == std::max({r.decide_at[2], r.decide_at[4], r.decide_at[7]}));
    CHECK(r.latency() < one.latency());
    for (const MessageHop& m : r.messages) {
        if (m.kind != MessageKind::action) continue;
        INFO("action message " << m.src << " -> " << m.dst);
        CHECK(groups[static_cast<std::size_t>(m.src)] == groups[static_cast<std::size_t>(m.dst)]);
        CHECK(m.dst == m.src + 1);
    }
    // Every decider knows the actions of its group's earlier robots, no other.
    for (int d = 0; d < 8; ++d)
        for (int s = 0; s < 8; ++s)
            CHECK(r.knows_action(d, s) == (s < d && groups[static_cast<std::size_t>(s)] ==
                                                        groups[static_cast<std::size_t>(d)]));
}

TEST_CASE(
    "a local sandbox decides as the full one when the others are beyond the horizon's "
    "reach (exact model)") {
    ScenarioDef d = scenario(3, 90);
    d.model.alpha = 0;  // loads are their means: the sampled worlds are the true one
    d.model.p_leak = 0;
    const ScenarioInfo info = d.info();
    const KernelHost host;
    int compared = 0, differ_from_base = 0;
    for (int p = 3; p <= 14; ++p) {
        std::vector<RobotView> robots(3);
        for (int i = 0; i < 3; ++i) robots[static_cast<std::size_t>(i)].id = i;
        robots[0].position = robots[0].hop_target = robots[0].action_target = p;
        for (int i = 1; i < 3; ++i) {  // far ahead (more than k (m + 2) = 24), working
            RobotView& r = robots[static_cast<std::size_t>(i)];
            r.position = r.hop_target = r.action_target = r.task_segment = 60 + 5 * i;
            r.activity = Activity::working;
        }
        std::vector<TaskView> tasks(static_cast<std::size_t>(info.segments) + 1);
        for (int s = 1; s < p; ++s) tasks[static_cast<std::size_t>(s)].status = TaskStatus::done;
        for (int i = 1; i < 3; ++i) {
            TaskView& t = tasks[static_cast<std::size_t>(60 + 5 * i)];
            t.status = TaskStatus::assigned;
            t.holder = i;
        }
        Observation obs;
        obs.scenario = &info;
        obs.robots = robots;
        obs.tasks = tasks;
        obs.self = 0;
        std::vector<ActionList> ranked;
        for (const char* sandbox : {"full", "local"}) {
            auto roll = rollout_library().create(opts({{"sandbox", sandbox}}));
            RunContext ctx;
            ctx.scenario = &info;
            ctx.host = &host;
            ctx.sampling_rng = Rng(7);
            roll->begin_run(ctx);
            ranked.emplace_back();
            roll->rank(obs, ranked.back());
        }
        INFO("decider at " << p);
        REQUIRE(ranked[0].size() > 1);
        CHECK(ranked[0] == ranked[1]);
        ++compared;
        auto greedy = greedy_library().create({});
        ActionList g;
        greedy->rank(obs, g);
        differ_from_base += g.front() == ranked[0].front() ? 0 : 1;
    }
    CHECK(compared == 12);
    WARN("the rollout's first choice differs from greedy's at " << differ_from_base << "/12");
}

TEST_CASE("partitioned rollout: the same runs whatever the thread count") {
    PolicySpec spec;
    spec.library = &rollout_library();
    spec.config = opts({{"partition", "groups"}, {"p0", "0.5"}, {"samples", "2"}});
    const ScenarioDef a = scenario(6, 90);
    ScenarioDef b = scenario(10, 120);
    b.name = "ten";
    REQUIRE(comm::set_key(b.comm, "comm", "aloha"));
    std::vector<Job> jobs;
    for (std::uint64_t r = 0; r < 8; ++r) jobs.push_back(Job{static_cast<int>(r % 2), 0, r / 2});
    same_across_threads({a, b}, spec, jobs);
    // One run with its decisions' trials on 2 threads (a base with rank_batch).
    const ScenarioInfo info = a.info();
    TaskField field;
    field.generate(info, a.seed, 1);
    std::vector<std::uint64_t> hashes;
    for (int threads : {1, 2}) {
        const KernelHost host(threads);
        auto p = rollout_library().create(spec.config);
        Simulation sim(info);
        const RunContext ctx = sim.start(field, run_setup(a, 1, {.host = &host}));
        hashes.push_back(sim.run(*p, ctx).trace_hash);
    }
    CHECK(hashes[0] == hashes[1]);
}

// Asks for groups in the middle of a round (a misuse: RoundControl is for begin_run).
class LatePartition final : public Policy {
public:
    void begin_run(const RunContext& ctx) override {
        rounds_ = ctx.rounds;
        calls_ = 0;
    }
    void rank(const Observation& obs, ActionList& out) override {
        if (++calls_ == 3) rounds_->partition(0.5);
        if (calls_ > 3) groups += obs.group >= 0 ? 1 : 0;
        for (int s : obs.free_tasks_within_reach()) {
            out.push_back({s - obs.position(), true});
            return;
        }
        out.push_back({obs.last_in_reach() - obs.position(), false});
    }
    int groups = 0;

private:
    RoundControl* rounds_ = nullptr;
    int calls_ = 0;
};

TEST_CASE("groups asked for during a round apply from the next round on") {
    for (const char* comm : {"ideal", "aloha"}) {
        ScenarioDef d = scenario(6, 60);
        REQUIRE(comm::set_key(d.comm, "comm", comm));
        LatePartition p;
        INFO(comm);
        CHECK(simulate_one(d, p, 0).status == RunStatus::ok);
        CHECK(p.groups > 0);
    }
}

TEST_CASE("partition options are checked") {
    CHECK_THROWS(rollout_library().create(opts({{"p0", "0.5"}})));  // needs partition=groups
    CHECK_THROWS(rollout_library().create(opts({{"partition", "groups"}, {"p0", "1.5"}})));
    CHECK_THROWS(rollout_library().create(opts({{"partition", "rings"}})));
    CHECK_THROWS(rollout_library().create(opts({{"sandbox", "local"}, {"score", "completion"}})));
    CHECK_THROWS(rollout_library().create(opts({{"neighbours", "-1"}})));
    CHECK_THROWS(rollout_library().create(opts({{"neighbours", "6"}})));  // needs sandbox=local
    CHECK_NOTHROW(rollout_library().create(opts({{"sandbox", "local"}, {"neighbours", "6"}})));
    // A rollout loaded as the base (by path) cannot partition the run's rounds.
    auto nested = rollout_library().create(
        opts({{"base", std::string(SEQALLOC_TEST_PLUGIN_DIR) + "/seqalloc_rollout.so"},
              {"base.partition", "groups"}}));
    CHECK_THROWS(simulate_one(scenario(4, 40), *nested, 0));
    // A horizon beyond the pipeline: the neighbourhood is capped by the pipeline.
    auto far =
        rollout_library().create(opts({{"partition", "groups"}, {"horizon", "3e9"}, {"p0", "1"}}));
    CHECK(simulate_one(scenario(3, 30), *far, 0).status == RunStatus::ok);
    CHECK_NOTHROW(rollout_library().create(opts({{"partition", "groups"}})));
    // A subnormal value is a number (the option's range decides), an overflow is not.
    CHECK_NOTHROW(rollout_library().create(opts({{"partition", "groups"}, {"p0", "4.9e-324"}})));
    CHECK_THROWS(rollout_library().create(opts({{"horizon", "1e400"}})));
}
