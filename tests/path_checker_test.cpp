// Tests of the independent path checker, including the property test against the world.
#include "common/paths/path_checker.h"

#include <gtest/gtest.h>

#include "common/core/rng.h"
#include "common/maps/map_generator.h"

namespace skylane {
namespace {

Position At(NodeId n) { return Position{n, kNoNode, 0, 0}; }
Position On(NodeId u, NodeId v, int p, int k) { return Position{u, v, p, k}; }

std::shared_ptr<Graph> Corridor() {
  // 0 -(1 step)- 1 -(3 steps)- 2 -(1 step)- 3
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode({});
  g->AddEdge(0, 1, 1.0);
  g->AddEdge(1, 2, 3.0);
  g->AddEdge(2, 3, 1.0);
  return g;
}

TEST(PathChecker, AcceptsAValidPathAndCountsItsCost) {
  auto g = Corridor();
  const Task t{{0}, {3}};
  const std::vector<TimedPath> p{{{At(0), At(1), On(1, 2, 1, 3), On(1, 2, 2, 3), At(2), At(3)}}};
  const CheckResult r = CheckPaths(*g, t, p);
  EXPECT_TRUE(r.ok) << r.Summary();
  EXPECT_EQ(PathsCost(p), 5);
}

TEST(PathChecker, RejectsTeleportsWrongDurationsAndWrongEnds) {
  auto g = Corridor();
  const Task t{{0}, {3}};
  EXPECT_FALSE(CheckPaths(*g, t, {{{At(0), At(2), At(3)}}}).ok);         // not adjacent
  EXPECT_FALSE(CheckPaths(*g, t, {{{At(0), At(1), At(2), At(3)}}}).ok);  // 3-step edge in 1
  EXPECT_FALSE(CheckPaths(*g, t, {{{At(0), At(1), On(1, 2, 1, 2), At(2)}}}).ok);  // wrong k
  EXPECT_FALSE(CheckPaths(*g, t, {{{At(1), On(1, 2, 1, 3)}}}).ok);                // wrong start
  EXPECT_FALSE(CheckPaths(*g, t, {{{At(0), At(1)}}}).ok);                         // not at goal
  EXPECT_TRUE(CheckPaths(*g, t, {{{At(0), At(1)}}}, {.require_arrival = false}).ok);
  EXPECT_FALSE(CheckPaths(*g, Task{{0}, {1}}, {{{At(0), At(1), At(1)}}}).ok);  // goal early
}

TEST(PathChecker, FindsVertexAndHeadOnConflicts) {
  auto g = Corridor();
  // Vertex: both at 1 at t=1.
  CheckResult r = CheckPaths(*g, Task{{0, 2}, {3, 0}},
                             {{{At(0), At(1), On(1, 2, 1, 3), On(1, 2, 2, 3), At(2), At(3)}},
                              {{At(2), On(2, 1, 1, 3), On(2, 1, 2, 3), At(1), At(0)}}});
  ASSERT_FALSE(r.ok);
  EXPECT_EQ(r.conflicts.at(0).type, EventType::kEdgeCollision);
  // One-step swap.
  r = CheckPaths(*g, Task{{0, 1}, {1, 0}}, {{{At(0), At(1)}}, {{At(1), At(0)}}});
  ASSERT_EQ(r.conflicts.size(), 1u);
  EXPECT_EQ(r.conflicts[0].type, EventType::kEdgeCollision);
  // Stay-at-goal: a parked drone blocks its goal forever.
  const std::vector<TimedPath> parked{{{At(0), At(1)}}, {{At(3), At(2)}}};
  EXPECT_TRUE(CheckPaths(*g, Task{{0, 3}, {1, 2}}, parked).ok);
  // Drone 0 reaches its goal 0 at t=1; drone 1 flies 2->1->0 and reaches 0 at t=4.
  const std::vector<TimedPath> into_goal{{{At(1), At(0)}},
                                         {{At(2), On(2, 1, 1, 3), On(2, 1, 2, 3), At(1), At(0)}}};
  const Task t2{{1, 2}, {0, 3}};
  EXPECT_TRUE(CheckPaths(*g, t2, into_goal, {.vanish_at_goal = true, .require_arrival = false}).ok);
  r = CheckPaths(*g, t2, into_goal, {.vanish_at_goal = false, .require_arrival = false});
  ASSERT_EQ(r.conflicts.size(), 1u);
  EXPECT_EQ(r.conflicts[0].time, 4);
}

// Property: on random maps with random actions, the checker accepts a recorded episode exactly
// when the world reported no collision, and finds the same number of collisions.
TEST(PathCheckerProperty, AgreesWithTheWorldOnRandomEpisodes) {
  int with_collision = 0, without = 0;
  for (int m = 0; m < 6; ++m) {
    GenerateOptions o;
    o.kind = m % 2 ? MapKind::kRoad : MapKind::kNearGrid;
    o.nodes = 6 + 3 * m;
    o.seed = 100 + m;
    o.step_length = m < 3 ? 20.0 : 7.0;  // 1-step edges and multi-step edges
    const Map map = GenerateMap(o);
    const Graph& g = *map.graph;
    for (const bool vanish : {true, false}) {
      for (const CollisionMode mode : {CollisionMode::kEndEpisode, CollisionMode::kRemoveDrones}) {
        World world(map.graph,
                    WorldConfig{.vanish_at_goal = vanish, .on_collision = mode, .max_steps = 30});
        Rng rng(MixSeed(m, vanish * 2 + (mode == CollisionMode::kRemoveDrones)));
        for (int ep = 0; ep < 250; ++ep) {
          const int drones = 2 + static_cast<int>(rng.Uniform(std::min(4, g.NumNodes() - 1)));
          const Task task = GenerateTask(g.NumNodes(), drones, m * 7919 + ep, ep);
          world.Reset(task);
          PathRecorder rec;
          rec.Start(world);
          while (!world.done()) {
            std::vector<NodeId> actions;
            for (const DroneState& d : world.drones()) {
              const auto& nb = g.Neighbors(d.pos.node);
              const uint64_t pick = rng.Uniform(nb.size() + 2);
              actions.push_back(pick < nb.size() ? nb[pick].node
                                                 : (pick == nb.size() ? d.pos.node : 999));
            }
            world.Step(actions);
            rec.Record(world);
          }
          const CheckResult r =
              CheckPaths(g, task, rec.paths(), CheckOptions{vanish, /*require_arrival=*/false});
          ASSERT_TRUE(r.errors.empty()) << r.Summary();
          ASSERT_EQ(r.ok, world.total_collisions() == 0) << "map " << m << " ep " << ep << "\n"
                                                         << r.Summary();
          ASSERT_EQ(static_cast<int>(r.conflicts.size()), world.total_collisions())
              << "map " << m << " ep " << ep << " vanish " << vanish << "\n"
              << r.Summary();
          (world.total_collisions() ? with_collision : without)++;
        }
      }
    }
  }
  // The property is only meaningful when both outcomes occur often.
  EXPECT_GT(with_collision, 500);
  EXPECT_GT(without, 500);
}

}  // namespace
}  // namespace skylane
