// The fleet rule (FleetStep) on gridlocks seen at scale: a train shuttling in and out of a dead
// end, and no collision ever on crowded generated road maps.
#include <gtest/gtest.h>

#include "common/core/task.h"
#include "common/maps/map_generator.h"
#include "common/paths/path_checker.h"
#include "common/policy/episode_runner.h"
#include "common/policy/fleet_step.h"
#include "common/policy/search_policy.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

using testing_fixtures::MakeGraph;

// The dead end 3-2-1-0 (0 a leaf; 3-2 takes 6 steps, 2-1 five, 1-0 one) hangs off the ring
// 3-4-6-8-7-5-3. This is the road72 livelock (eval seed 7, 100 drones, episode 2) in small: a
// drone at the mouth (3) wants the leaf, the drones inside (at 2 and 1) must come out, and the
// mouth's other neighbours are taken.
std::shared_ptr<Graph> DeadEnd() {
  return MakeGraph(9, {{0, 1, 1.0},
                       {1, 2, 5.0},
                       {2, 3, 6.0},
                       {3, 4, 3.0},
                       {3, 5, 7.0},
                       {4, 6, 4.0},
                       {5, 7, 4.0},
                       {6, 8, 4.0},
                       {8, 7, 4.0}});
}

// Drones 0 and 1 inside want out (goals 8 and 6), drone 2 at the mouth wants the leaf, drone 3
// (at 4) wants into the dead end as well; in the five-drone tasks drone 4 (at 5) too.
const std::vector<Task> kDeadEndTasks = {
    {{2, 1, 3, 4}, {8, 6, 0, 2}},
    {{2, 1, 3, 4, 5}, {8, 6, 0, 2, 1}},
    {{2, 1, 3, 4, 5}, {8, 6, 0, 1, 2}},
    {{2, 1, 3, 4, 5}, {8, 6, 0, 7, 2}},
};

TEST(FleetGridlock, TheDroneAtTheMouthOfADeadEndDoesNotPushTheDronesInsideBackIn) {
  auto g = DeadEnd();
  auto sp = std::make_shared<const ShortestPaths>(g);
  World w(g, WorldConfig{true, CollisionMode::kEndEpisode, 100});
  w.Reset(kDeadEndTasks[0]);
  FleetStep step(sp, true);
  std::vector<NodeId> actions;
  step.Decide(w.drones(), &actions);
  // Before: drone 2 (no free node to step aside to) pushed drone 0 back to 1 and drone 1 on to the
  // leaf, and a few steps later the dead-end retreat pushed the whole train out again.
  EXPECT_NE(actions[0], 1);
  EXPECT_NE(actions[1], 0);
  EXPECT_NE(actions[2], 2);  // it makes way instead
}

TEST(FleetGridlock, ATrainInADeadEndComesOutAndEveryDroneArrives) {
  auto g = DeadEnd();
  auto sp = std::make_shared<const ShortestPaths>(g);
  for (size_t k = 0; k < kDeadEndTasks.size(); ++k) {
    const Task& task = kDeadEndTasks[k];
    SearchPolicy p(sp, SearchConfig{0.0, true, SearchRule::kFleet});
    World w(g, WorldConfig{true, CollisionMode::kEndEpisode, 200});
    std::vector<Policy*> ps(task.starts.size(), &p);
    PathRecorder rec;
    EpisodeOptions opt;
    opt.recorder = &rec;
    const EpisodeStats s = RunEpisode(w, task, ps, opt);
    // Before: a livelock (in task 0 of period 12: the train shuttled in and out) until the step
    // limit; nobody arrived in tasks 0, 1 and 2, one drone in task 3.
    EXPECT_FALSE(s.collision) << "task " << k;
    EXPECT_EQ(s.arrived, static_cast<int>(task.starts.size())) << "task " << k;
    EXPECT_LT(s.steps, 80) << "task " << k;
    const CheckResult c = CheckPaths(*g, task, rec.paths());
    EXPECT_TRUE(c.ok) << "task " << k << ": " << c.Summary();
  }
}

// Every decision of the fleet rule is collision-free: crowded seeded episodes on generated road
// maps (where the dead-end, corridor and shift rules fire), both with vanishing and with parked
// drones; the paths check against the rules without the world's code.
TEST(FleetGridlock, NoCollisionOnCrowdedRoadMaps) {
  for (const uint64_t map_seed : {5u, 6u}) {
    GenerateOptions gen;
    gen.kind = MapKind::kRoad;
    gen.nodes = 200;
    gen.seed = map_seed;
    const Map map = GenerateMap(gen);
    auto sp = std::make_shared<const ShortestPaths>(map.graph);
    for (const bool vanish : {true, false}) {
      SearchPolicy p(sp, SearchConfig{0.0, vanish, SearchRule::kFleet});
      for (uint64_t ep = 0; ep < 6; ++ep) {
        const int drones = vanish ? 70 : 30;
        const Task task = GenerateTask(map.graph->NumNodes(), drones, 11, ep);
        World w(map.graph, WorldConfig{vanish, CollisionMode::kEndEpisode, 1500});
        std::vector<Policy*> ps(drones, &p);
        PathRecorder rec;
        EpisodeOptions opt;
        opt.recorder = &rec;
        const EpisodeStats s = RunEpisode(w, task, ps, opt);
        EXPECT_FALSE(s.collision) << "map " << map_seed << " vanish " << vanish << " ep " << ep;
        EXPECT_EQ(s.collisions, 0);
        // Crowded episodes may end unfinished (and parked drones block for good): the check is
        // for collisions and legal moves, not arrival.
        const CheckResult c =
            CheckPaths(*map.graph, task, rec.paths(), CheckOptions{vanish, false});
        EXPECT_TRUE(c.ok) << "map " << map_seed << " vanish " << vanish << " ep " << ep << ": "
                          << c.Summary();
      }
    }
  }
}

}  // namespace
}  // namespace skylane
