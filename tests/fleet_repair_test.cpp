// The fleet rule's gridlock repair (FleetRepair): pinned decisions, a recorded gridlock that the
// rule alone never leaves, and no collision with the repair on crowded road maps.
#include "common/policy/fleet_repair.h"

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

SearchConfig Fleet(bool vanish, bool repair) {
  SearchConfig c;
  c.vanish_at_goal = vanish;
  c.rule = SearchRule::kFleet;
  c.gridlock_repair = repair;
  return c;
}

TEST(FleetRepair, PinnedDronesDecideFirstAndTheOthersKeepOffTheBlockedNodes) {
  // 0 - 1 - 2 - 3, and 1 - 4: drone 0 at 0 wants 3 (through 1), drone 1 at 2 is pinned to wait,
  // node 1 is blocked (a pinned drone still has to pass it), so drone 0 may not take it.
  auto g = MakeGraph(5, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {1, 4, 1.0}});
  auto sp = std::make_shared<const ShortestPaths>(g);
  World w(g, WorldConfig{true, CollisionMode::kEndEpisode, 50});
  w.Reset(Task{{0, 2}, {3, 4}});
  FleetStep step(sp, true);
  std::vector<NodeId> actions;
  ASSERT_TRUE(step.Decide(w.drones(), &actions));
  EXPECT_EQ(actions[1], 1);  // unpinned: drone 1 (fewer steps left) goes first
  EXPECT_EQ(actions[0], 0);
  const std::vector<NodeId> pinned = {kNoNode, 2};
  std::vector<char> blocked(5, 0);
  const FleetStep::Pins wait{pinned, blocked};
  ASSERT_TRUE(step.Decide(w.drones(), &actions, &wait));
  EXPECT_EQ(actions[1], 2);  // pinned: waits
  EXPECT_EQ(actions[0], 1);  // node 1 is free now
  blocked[1] = 1;
  const FleetStep::Pins wait_blocked{pinned, blocked};
  ASSERT_TRUE(step.Decide(w.drones(), &actions, &wait_blocked));
  EXPECT_EQ(actions[1], 2);
  EXPECT_EQ(actions[0], 0);  // node 1 is blocked: it waits
  // A pinned move onto a node held by a drone off the plan is refused (the caller drops the
  // pins) and the rule decides alone.
  const std::vector<NodeId> into_other = {1, kNoNode};
  const std::vector<char> none(5, 0);
  w.Reset(Task{{0, 1}, {3, 4}});
  const FleetStep::Pins refused{into_other, none};
  EXPECT_FALSE(step.Decide(w.drones(), &actions, &refused));
  EXPECT_EQ(actions[1], 4);  // the rule: drone 1 leaves toward its goal
}

TEST(FleetRepair, RejectsBadOptions) {
  auto g = MakeGraph(2, {{0, 1, 1.0}});
  auto sp = std::make_shared<const ShortestPaths>(g);
  FleetRepairOptions o;
  o.group_steps = o.stuck_steps + 1;
  EXPECT_THROW(FleetRepair(sp, true, o), std::invalid_argument);
  o = FleetRepairOptions{};
  o.horizon = 0;
  EXPECT_THROW(FleetRepair(sp, true, o), std::invalid_argument);
}

// A recorded gridlock: generated 200-node road map (seed kMapSeed), 110 drones, task (11,
// kEpisode) (skylane-eval --map M --policy search --drones 110 --episodes 10 --seed 11
// --max-steps 1500 --gridlock-repair off: episode 7 ends with 87 of 110 arrived). The fleet rule
// alone leaves drones standing in queues that wait on each other until the step limit; with the
// repair every drone arrives (in 409 steps), without a collision, on paths the independent
// checker accepts.
constexpr uint64_t kMapSeed = 6;
constexpr uint64_t kEpisode = 7;
constexpr int kDrones = 110;

TEST(FleetRepair, ARecordedGridlockOfTheRuleAloneIsRepairedAndEveryDroneArrives) {
  GenerateOptions gen;
  gen.kind = MapKind::kRoad;
  gen.nodes = 200;
  gen.seed = kMapSeed;
  const Map map = GenerateMap(gen);
  auto sp = std::make_shared<const ShortestPaths>(map.graph);
  const Task task = GenerateTask(map.graph->NumNodes(), kDrones, 11, kEpisode);
  for (const bool repair : {false, true}) {
    SearchPolicy p(sp, Fleet(true, repair));
    World w(map.graph, WorldConfig{true, CollisionMode::kEndEpisode, 1500});
    std::vector<Policy*> ps(kDrones, &p);
    PathRecorder rec;
    EpisodeOptions opt;
    opt.recorder = &rec;
    const EpisodeStats s = RunEpisode(w, task, ps, opt);
    EXPECT_FALSE(s.collision) << "repair " << repair;
    if (!repair) {
      EXPECT_LT(s.arrived, kDrones);  // the gridlock: still standing at step 1,500
      EXPECT_EQ(s.steps, 1500);
      continue;
    }
    EXPECT_EQ(s.arrived, kDrones);
    EXPECT_LT(s.steps, 1500);
    ASSERT_NE(p.repair(), nullptr);
    EXPECT_GT(p.repair()->stats().repairs, 0);
    EXPECT_EQ(p.repair()->stats().aborted, 0);
    const CheckResult c = CheckPaths(*map.graph, task, rec.paths());
    EXPECT_TRUE(c.ok) << c.Summary();
  }
}

// With the repair, crowded episodes on generated road maps stay collision-free, with vanishing
// and with parked drones, and the repair runs in them (so its plans are what is checked).
TEST(FleetRepair, NoCollisionOnCrowdedRoadMapsWithTheRepair) {
  int64_t repairs = 0;
  for (const uint64_t map_seed : {5u, 6u}) {
    GenerateOptions gen;
    gen.kind = MapKind::kRoad;
    gen.nodes = 200;
    gen.seed = map_seed;
    const Map map = GenerateMap(gen);
    auto sp = std::make_shared<const ShortestPaths>(map.graph);
    for (const bool vanish : {true, false}) {
      SearchPolicy p(sp, Fleet(vanish, true));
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
        const CheckResult c =
            CheckPaths(*map.graph, task, rec.paths(), CheckOptions{vanish, false});
        EXPECT_TRUE(c.ok) << "map " << map_seed << " vanish " << vanish << " ep " << ep << ": "
                          << c.Summary();
      }
      repairs += p.repair()->stats().repairs;
    }
  }
  EXPECT_GT(repairs, 0);
}

}  // namespace
}  // namespace skylane
