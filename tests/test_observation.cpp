// The Observation helpers policies use in place of their own loops: the free tasks within
// reach and the gap a move would open (the connectivity rule of §IV-C, as the kernel applies it).
#include <catch2/catch.hpp>
#include <seqalloc/observation.hpp>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/kernel/decision_rounds.hpp"
#include "sim_helpers.hpp"

using namespace seqalloc;

namespace {

struct World {
    ScenarioInfo info;
    std::vector<RobotView> robots;
    std::vector<TaskView> tasks;
    Observation at(int self) const {
        Observation o;
        o.scenario = &info;
        o.self = self;
        o.robots = robots;
        o.tasks = tasks;
        return o;
    }
};

World line(std::vector<int> positions, int segments = 20) {
    World w;
    w.info.segments = segments;
    w.info.reach = 4;
    w.tasks.assign(static_cast<std::size_t>(segments) + 1, TaskView{});
    for (int i = 0; i < static_cast<int>(positions.size()); ++i) {
        RobotView r;
        r.id = i;
        r.position = r.hop_target = r.action_target = positions[static_cast<std::size_t>(i)];
        w.robots.push_back(r);
    }
    return w;
}

std::vector<int> list(const FreeTasks& f) {
    std::vector<int> out;
    for (int s : f) out.push_back(s);
    return out;
}

}  // namespace

TEST_CASE("free_tasks_within_reach: free tasks from my segment to min(p + k, n_s), nearest first") {
    World w = line({0, 3, 18});
    w.tasks[2].status = TaskStatus::done;
    w.tasks[4].status = TaskStatus::assigned;
    CHECK(list(w.at(0).free_tasks_within_reach()) ==
          std::vector<int>{1, 3});  // segment 0 holds no task
    CHECK(list(w.at(1).free_tasks_within_reach()) == std::vector<int>{3, 5, 6, 7});
    CHECK(w.at(2).last_in_reach() == 20);
    CHECK(list(w.at(2).free_tasks_within_reach()) == std::vector<int>{18, 19, 20});
    for (auto& t : w.tasks) t.status = TaskStatus::done;
    CHECK(list(w.at(1).free_tasks_within_reach()).empty());
}

TEST_CASE(
    "gap_after and move_would_pause follow the kernel's rule: at most k to the robot behind") {
    const World w = line({2, 5, 9});
    const Observation rear = w.at(0), mid = w.at(1), front = w.at(2);
    CHECK(rear.gap_after(2) == -1);  // nobody behind the rear robot
    CHECK(rear.gap_after(4) == 1);   // past the robot at 5, that one is behind
    CHECK_FALSE(rear.move_would_pause(4));
    CHECK(mid.gap_after(0) == 3);
    CHECK(mid.gap_after(1) == 4);
    CHECK(mid.gap_after(2) == 5);
    CHECK_FALSE(mid.move_would_pause(1));
    CHECK(mid.move_would_pause(2));  // 7 - 2 = 5 > k
    CHECK(mid.gap_after(4) == 7);    // on 9, beside the front robot: the one behind is at 2
    CHECK(front.gap_after(0) == 4);
    CHECK(front.move_would_pause(1));  // 10 - 5 = 5 > k
}

namespace {
class Hold final : public Policy {
public:
    void rank(const Observation&, ActionList& out) override { out.push_back({0, false}); }
};
}  // namespace

TEST_CASE("move_would_pause predicts the kernel's pauses when the others stand still") {
    Rng rng(11);
    Hold hold;
    int pauses = 0, moves = 0;
    for (int trial = 0; trial < 40; ++trial) {
        std::vector<int> pos{0};
        for (int i = 1; i < 4; ++i) pos.push_back(pos.back() + static_cast<int>(rng.below(5)));
        World w = line(pos);
        // Tasks up to every move's end are done: moving on then leaves no task behind.
        for (int s = 1; s <= pos.back() + 4; ++s)
            w.tasks[static_cast<std::size_t>(s)].status = TaskStatus::done;
        TaskField field;
        field.load.assign(w.tasks.size(), 1);
        field.leak.assign(w.tasks.size(), 0);
        for (int i = 0; i < 4; ++i) {
            const Observation obs = w.at(i);
            for (int f = 1; f <= 4 && obs.position() + f <= obs.segments(); ++f) {
                Simulation sim(w.info);
                sim.restore(obs, field, ideal_rounds());
                REQUIRE(sim.force(i, {f, false}) == Rejection::none);
                bool paused = false;
                for (int step = 1; step <= f + 1 && !paused; ++step) {
                    sim.advance(hold, sim.now() + kTicksPerStep);
                    paused = sim.robots()[static_cast<std::size_t>(i)].activity == Activity::paused;
                }
                INFO("positions " << pos[0] << " " << pos[1] << " " << pos[2] << " " << pos[3]
                                  << ", robot " << i << ", forward " << f);
                CHECK(paused == obs.move_would_pause(f));
                pauses += paused;
                ++moves;
            }
        }
    }
    CHECK(pauses > 10);  // both outcomes are exercised
    CHECK(pauses < moves - 10);
}
