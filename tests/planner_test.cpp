// The fleet planner (prioritised SIPP): reservations and safe intervals on multi-step edges, every
// plan passes the path checker and replays in the world without a collision, it never beats the
// brute-force optimum and mostly equals it on tiny instances, and it scales to a road-map fleet.
#include <gtest/gtest.h>

#include <iostream>

#include "common/maps/map_generator.h"
#include "common/policy/episode_runner.h"
#include "common/policy/plan_policy.h"
#include "common/solver/joint_search.h"
#include "common/solver/sipp_planner.h"
#include "graph_fixtures.h"
#include "plan_replay.h"

namespace skylane {
namespace {

using testing_fixtures::ExpectReplays;
using testing_fixtures::MakeGraph;

TEST(ReservationTable, OppositeFlightsBlockTheirWholeSpan) {
  // 0 -(3 steps)- 1
  auto g = MakeGraph(2, {{0, 1, 3}});
  ReservationTable table(*g);
  // a drone flies 1 -> 0 during steps 2..4 (AT 1 at times 0..2, AT 0 at time 5)
  TimedPath p;
  for (int t = 0; t <= 2; ++t) p.states.push_back({1, kNoNode, 0, 0});
  p.states.push_back({1, 0, 1, 3});
  p.states.push_back({1, 0, 2, 3});
  p.states.push_back({0, kNoNode, 0, 0});
  table.Reserve(p, true);  // parked at 0 from time 5
  const EdgeId e = g->FindEdge(0, 1);
  // flying 0 -> 1 (3 steps) must not share a step with 2..4
  EXPECT_EQ(table.EarliestDeparture(0, 1, e, 3, 0, 100), 5);
  // a 1-step flight leaving at 1 finishes before step 2
  EXPECT_EQ(table.EarliestDeparture(0, 1, e, 1, 1, 100), 1);
  EXPECT_EQ(table.EarliestDeparture(0, 1, e, 1, 2, 100), 5);
  EXPECT_EQ(table.EarliestDeparture(0, 1, e, 1, 2, 4), -1);
  // the same direction is never blocked
  EXPECT_EQ(table.EarliestDeparture(1, 0, e, 3, 0, 100), 0);
  // the node: busy at 0..2 at node 1, at 5 forever at node 0 (parked)
  EXPECT_FALSE(table.NodeFree(1, 2, 2));
  EXPECT_TRUE(table.NodeFree(1, 3, 50));
  EXPECT_FALSE(table.NodeFree(0, 1000, 1000));
  EXPECT_TRUE(table.NodeFree(0, 0, 4));
  table.Clear();
  EXPECT_TRUE(table.NodeFree(1, 0, 2));
  EXPECT_EQ(table.EarliestDeparture(0, 1, e, 3, 0, 100), 0);
}

TEST(SippPlanner, LongHeadOnEdgeWithASiding) {
  // 3 -(1)- 0 ==(20 steps)== 1 -(1)- 4, siding 0 -(1)- 2: drone 1 must wait in the siding until
  // drone 0 has flown the whole long edge.
  auto g = MakeGraph(5, {{0, 1, 20}, {0, 2, 1}, {3, 0, 1}, {1, 4, 1}});
  const Task task{{3, 4}, {4, 2}};
  for (bool vanish : {true, false}) {
    PlannerOptions o;
    o.vanish_at_goal = vanish;
    o.horizon = 200;
    const PlannerResult r = SippPlanner(std::make_shared<const ShortestPaths>(g), o).Plan(task);
    ASSERT_TRUE(r.solved());
    const CheckResult check = CheckPaths(*g, task, r.paths, CheckOptions{vanish, true});
    EXPECT_TRUE(check.ok) << check.Summary();
    EXPECT_EQ(r.cost, JointOptimalCost(*g, task, vanish).cost);
    ExpectReplays(g, task, r.paths, vanish, 200);
  }
}

TEST(SippPlanner, CorridorWithoutASidingHasNoPlan) {
  auto line = MakeGraph(3, {{0, 1, 1}, {1, 2, 2}});
  PlannerOptions o;
  o.horizon = 50;
  o.max_iterations = 20;
  const PlannerResult r =
      SippPlanner(std::make_shared<const ShortestPaths>(line), o).Plan(Task{{0, 2}, {2, 0}});
  EXPECT_FALSE(r.solved());
  EXPECT_TRUE(r.paths.empty());
  EXPECT_EQ(r.attempts, 21);  // the first order and 20 restarts
}

TEST(SippPlanner, ValidAndNearOptimalOnTinyInstances) {
  std::vector<std::shared_ptr<const Graph>> maps;
  maps.push_back(MakeGraph(6, {{0, 1, 1}, {1, 2, 2}, {2, 3, 1}, {3, 4, 3}, {2, 5, 1}}));
  maps.push_back(MakeGraph(5, {{0, 1, 2}, {1, 2, 1}, {2, 3, 3}, {3, 4, 1}, {4, 0, 2}}));
  for (uint64_t seed : {3, 4, 5}) {
    GenerateOptions o;
    o.nodes = 7;
    o.seed = seed;
    o.spacing = 10.0;
    o.step_length = 5.0;  // edges of 1..3 steps
    maps.push_back(GenerateMap(o).graph);
  }
  int feasible = 0, planned = 0, optimal = 0, m = 0;
  for (const auto& g : maps) {
    auto sp = std::make_shared<const ShortestPaths>(g);
    for (bool vanish : {true, false}) {
      for (int drones : {2, 3}) {
        for (uint64_t ep = 0; ep < 6; ++ep) {
          const Task task = GenerateTask(g->NumNodes(), drones, 200 + m, ep);
          const JointSearchResult brute = JointOptimalCost(*g, task, vanish);
          ASSERT_FALSE(brute.limit);
          PlannerOptions o;
          o.vanish_at_goal = vanish;
          o.horizon = 100;
          o.max_iterations = 50;
          const PlannerResult r = SippPlanner(sp, o).Plan(task);
          if (!brute.solved) {
            EXPECT_FALSE(r.solved());  // a valid plan would contradict the brute force
            continue;
          }
          ++feasible;
          if (!r.solved()) continue;  // prioritised planning is incomplete
          ++planned;
          const CheckResult check = CheckPaths(*g, task, r.paths, CheckOptions{vanish, true});
          ASSERT_TRUE(check.ok) << check.Summary();
          EXPECT_EQ(PathsCost(r.paths), r.cost);
          EXPECT_GE(r.cost, brute.cost);
          EXPECT_GE(r.cost, r.lower_bound);
          EXPECT_LE(r.cost, r.first_cost);
          if (r.cost == brute.cost) ++optimal;
          ExpectReplays(g, task, r.paths, vanish, 100);
        }
      }
      ++m;
    }
  }
  std::cout << "planner on tiny instances: " << feasible << " feasible, " << planned << " planned, "
            << optimal << " at the brute-force optimum\n";
  EXPECT_GT(feasible, 80);
  EXPECT_GE(planned * 10, feasible * 9);
  EXPECT_GE(optimal * 10, planned * 9);
}

TEST(SippPlanner, RoadMapFleetIsCollisionFree) {
  GenerateOptions go;
  go.kind = MapKind::kRoad;
  go.nodes = 300;
  go.seed = 3;
  const Map map = GenerateMap(go);
  auto sp = std::make_shared<const ShortestPaths>(map.graph);
  for (bool vanish : {true, false}) {
    const Task task = GenerateTask(map.graph->NumNodes(), 40, 7, vanish ? 0 : 1);
    PlannerOptions o;
    o.vanish_at_goal = vanish;
    o.horizon = DefaultMaxSteps(*sp);
    o.max_iterations = 30;
    o.time_budget_ms = 1e9;  // the iteration limit decides: deterministic
    const PlannerResult r = SippPlanner(sp, o).Plan(task);
    ASSERT_TRUE(r.solved());
    const CheckResult check = CheckPaths(*map.graph, task, r.paths, CheckOptions{vanish, true});
    EXPECT_TRUE(check.ok) << check.Summary();
    EXPECT_GE(r.cost, r.lower_bound);
    EXPECT_LE(r.cost, r.first_cost);
    ExpectReplays(map.graph, task, r.paths, vanish, o.horizon);
  }
}

}  // namespace
}  // namespace skylane
