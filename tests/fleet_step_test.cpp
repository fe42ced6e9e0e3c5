// The fleet rule's joint decision (FleetStep): gridlocks that used to be fixed points now clear.
#include "common/policy/fleet_step.h"

#include <gtest/gtest.h>

#include "common/paths/path_checker.h"
#include "common/policy/episode_runner.h"
#include "common/policy/search_policy.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

using testing_fixtures::MakeGraph;

// A full room: the clique 0-1-2-3 whose only door is 0-4; outside, 4 branches to 5-7-9 and
// 6-8-10. Every edge takes one step.
std::shared_ptr<Graph> Room() {
  return MakeGraph(11, {{0, 1, 1.0},
                        {0, 2, 1.0},
                        {0, 3, 1.0},
                        {1, 2, 1.0},
                        {1, 3, 1.0},
                        {2, 3, 1.0},
                        {0, 4, 1.0},
                        {4, 5, 1.0},
                        {4, 6, 1.0},
                        {5, 7, 1.0},
                        {6, 8, 1.0},
                        {7, 9, 1.0},
                        {8, 10, 1.0},
                        {9, 10, 1.0}});
}

// Drone 0 at the door (4) wants into the room (0); drone 1 in the doorway (0) wants out, and so do
// the three drones filling the room; drones 5 and 6 outside want in behind drone 0. Nobody has a
// free node to step aside to, and pushing drone 1 back fails (the room is full of drones that
// want out through 0).
const Task kRoomTask{{4, 0, 1, 2, 3, 5, 6}, {0, 10, 9, 8, 6, 1, 2}};

TEST(FleetStep, AFullRoomWhoseDoorwayIsTakenFromOutsideIsNotAFixedPoint) {
  auto g = Room();
  auto sp = std::make_shared<const ShortestPaths>(g);
  World w(g, WorldConfig{true, CollisionMode::kEndEpisode, 100});
  w.Reset(kRoomTask);
  FleetStep step(sp, true);
  std::vector<NodeId> actions;
  step.Decide(w.drones(), &actions);
  // Plain priority inheritance left everybody waiting here (and the rule does not look at the
  // step count, so it stayed so forever). Now the drone at the door backs off, pushing the drone
  // behind it, and the doorway drone follows it out.
  EXPECT_NE(actions[0], 4);
  EXPECT_EQ(actions[1], 4);
  int moving = 0;
  for (DroneId i = 0; i < static_cast<DroneId>(actions.size()); ++i) {
    if (actions[i] != w.drones()[i].pos.node) ++moving;
  }
  EXPECT_GE(moving, 3);
}

TEST(FleetStep, AFullRoomWhoseDoorwayIsTakenFromOutsideEmptiesWithoutCollision) {
  auto g = Room();
  auto sp = std::make_shared<const ShortestPaths>(g);
  SearchPolicy p(sp, SearchConfig{0.0, true, SearchRule::kFleet});
  World w(g, WorldConfig{true, CollisionMode::kEndEpisode, 100});
  std::vector<Policy*> ps(kRoomTask.starts.size(), &p);
  PathRecorder rec;
  EpisodeOptions opt;
  opt.recorder = &rec;
  const EpisodeStats s = RunEpisode(w, kRoomTask, ps, opt);
  EXPECT_FALSE(s.collision);
  EXPECT_EQ(s.arrived, 7);
  const CheckResult c = CheckPaths(*g, kRoomTask, rec.paths());
  EXPECT_TRUE(c.ok) << c.Summary();
  EXPECT_EQ(PathsCost(rec.paths()), s.team_cost);
}

// 0 -3- 1 -3- 2 (steps). Drone 0 flies from 2 to its goal 1; drone 1 goes from 0 to 2 through 1.
// A node a drone is flying toward is reserved until it arrives, but drone 0 vanishes on arrival:
// drone 1 may set off as soon as it would arrive after drone 0 (one step after the start, not
// three steps later). The team cost is then the optimum, 3 + 7.
TEST(FleetStep, ADroneMayFlyTowardANodeWhoseInboundDroneVanishesThereFirst) {
  auto g = MakeGraph(3, {{0, 1, 3.0}, {1, 2, 3.0}});
  auto sp = std::make_shared<const ShortestPaths>(g);
  const Task task{{2, 0}, {1, 2}};
  SearchPolicy p(sp, SearchConfig{0.0, true, SearchRule::kFleet});
  World w(g, WorldConfig{true, CollisionMode::kEndEpisode, 50});
  std::vector<Policy*> ps(2, &p);
  PathRecorder rec;
  EpisodeOptions opt;
  opt.recorder = &rec;
  const EpisodeStats s = RunEpisode(w, task, ps, opt);
  EXPECT_FALSE(s.collision);
  EXPECT_EQ(s.arrived, 2);
  EXPECT_EQ(s.team_cost, 10);  // waiting for drone 0 to arrive first cost 12
  const CheckResult c = CheckPaths(*g, task, rec.paths());
  EXPECT_TRUE(c.ok) << c.Summary();
  // With parking at the goal the node stays taken: drone 1 has no way to its goal and must not
  // fly into the parked drone.
  SearchPolicy stay(sp, SearchConfig{0.0, false, SearchRule::kFleet});
  World ws(g, WorldConfig{false, CollisionMode::kEndEpisode, 50});
  std::vector<Policy*> pss(2, &stay);
  const EpisodeStats t = RunEpisode(ws, task, pss);
  EXPECT_FALSE(t.collision);
  EXPECT_EQ(t.arrived, 1);
}

}  // namespace
}  // namespace skylane
