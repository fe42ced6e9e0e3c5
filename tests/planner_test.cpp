// The fleet planner (prioritised SIPP): reservations and safe intervals on multi-step edges, every
// plan passes the path checker and replays in the world without a collision, it never beats the
// brute-force optimum and mostly equals it on tiny instances, its neighbourhoods pick the drones
// in the way, and every repair kind keeps the plan valid and never worse on a road-map fleet.
#include <gtest/gtest.h>

#include <iostream>

#include "common/maps/map_generator.h"
#include "common/policy/episode_runner.h"
#include "common/policy/plan_policy.h"
#include "common/solver/joint_search.h"
#include "common/solver/lns_neighbourhood.h"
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
  EXPECT_EQ(r.attempts, 22);  // the two first orders and 20 restarts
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

// The generated 300-node road map (seed 3) the fleet tests fly on.
Map RoadMap300() {
  GenerateOptions go;
  go.kind = MapKind::kRoad;
  go.nodes = 300;
  go.seed = 3;
  return GenerateMap(go);
}

TEST(SippPlanner, RoadMapFleetIsCollisionFree) {
  const Map map = RoadMap300();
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

// A unit-edge path through `nodes` (one node per time step).
TimedPath NodesPath(const std::vector<NodeId>& nodes) {
  TimedPath p;
  for (NodeId v : nodes) p.states.push_back({v, kNoNode, 0, 0});
  return p;
}

// 0-1-2-3-4 with a siding 2-5, and two separate edges 7-8, 9-10. Drone 0 (0 -> 4) waits at 0
// until drone 1 has left node 2 for the siding 5; drones 2 and 3 are elsewhere.
struct BlockedFixture {
  std::shared_ptr<const Graph> graph =
      MakeGraph(11, {{0, 1, 1}, {1, 2, 1}, {2, 3, 1}, {3, 4, 1}, {2, 5, 1}, {7, 8, 1}, {9, 10, 1}});
  Task task{{0, 2, 7, 9}, {4, 5, 8, 10}};
  std::vector<TimedPath> plan{NodesPath({0, 0, 0, 0, 1, 2, 3, 4}), NodesPath({2, 2, 2, 5}),
                              NodesPath({7, 8}), NodesPath({9, 10})};
  std::vector<int> delay{3, 0, 0, 0};
};

TEST(VisitIndex, RunsAtNodesAndReplacement) {
  BlockedFixture f;
  VisitIndex visits(f.graph->NumNodes(), f.task.NumDrones());
  for (int d = 0; d < f.task.NumDrones(); ++d) visits.Set(d, f.plan[d]);
  ASSERT_EQ(visits.At(0).size(), 1u);
  EXPECT_EQ(visits.At(0)[0].drone, 0);
  EXPECT_EQ(visits.At(0)[0].lo, 0);
  EXPECT_EQ(visits.At(0)[0].hi, 3);
  ASSERT_EQ(visits.At(2).size(), 2u);
  visits.Set(1, NodesPath({2, 5}));
  ASSERT_EQ(visits.At(2).size(), 2u);
  for (const auto& v : visits.At(2)) {
    if (v.drone == 1) {
      EXPECT_EQ(v.hi, 0);
    }
  }
  visits.Set(0, NodesPath({0, 1}));
  EXPECT_EQ(visits.At(2).size(), 1u);
  EXPECT_TRUE(visits.At(4).empty());
  // an edge of several steps: runs only where the drone is AT a node
  TimedPath flight;
  flight.states = {{9, kNoNode, 0, 0}, {9, 10, 1, 3}, {9, 10, 2, 3}, {10, kNoNode, 0, 0}};
  visits.Set(3, flight);
  ASSERT_EQ(visits.At(10).size(), 1u);
  EXPECT_EQ(visits.At(10)[0].lo, 3);
}

TEST(NeighbourhoodSelector, BlockingAndJunctionTakeTheDroneInTheWay) {
  BlockedFixture f;
  ShortestPaths sp(f.graph);
  VisitIndex visits(f.graph->NumNodes(), f.task.NumDrones());
  for (int d = 0; d < f.task.NumDrones(); ++d) visits.Set(d, f.plan[d]);
  Rng rng(3);
  std::vector<int> hood;
  for (NeighbourhoodKind kind : {NeighbourhoodKind::kBlocking, NeighbourhoodKind::kJunction}) {
    NeighbourhoodSelector two(sp, f.task, 2, false, 1u << static_cast<int>(kind));
    for (int rep = 0; rep < 10; ++rep) {
      EXPECT_EQ(two.Choose(f.plan, f.delay, visits, rng, &hood), kind);
      std::sort(hood.begin(), hood.end());
      EXPECT_EQ(hood, (std::vector<int>{0, 1})) << ToString(kind);
    }
  }
  // random: distinct drones, as many as asked (at most all of them)
  NeighbourhoodSelector three(sp, f.task, 3, false, 1u << 2);
  NeighbourhoodSelector all(sp, f.task, 9, false, 1u << 2);
  for (int rep = 0; rep < 10; ++rep) {
    EXPECT_EQ(three.Choose(f.plan, f.delay, visits, rng, &hood), NeighbourhoodKind::kRandom);
    std::sort(hood.begin(), hood.end());
    EXPECT_EQ(std::unique(hood.begin(), hood.end()), hood.end());
    EXPECT_EQ(hood.size(), 3u);
    all.Choose(f.plan, f.delay, visits, rng, &hood);
    EXPECT_EQ(hood.size(), 4u);
  }
  // without a delayed drone every kind falls back to random
  NeighbourhoodSelector blocking(sp, f.task, 2, false, 1u);
  EXPECT_EQ(blocking.Choose(f.plan, {0, 0, 0, 0}, visits, rng, &hood), NeighbourhoodKind::kRandom);
}

TEST(NeighbourhoodSelector, AdaptiveWeightsFollowTheGains) {
  BlockedFixture f;
  ShortestPaths sp(f.graph);
  NeighbourhoodSelector s(sp, f.task, 2, true);
  s.Reward(NeighbourhoodKind::kBlocking, 10, 200);
  s.Reward(NeighbourhoodKind::kRandom, 0, 200);
  EXPECT_GT(s.weights()[0], 1.0);
  EXPECT_LT(s.weights()[2], 1.0);
  NeighbourhoodSelector fixed(sp, f.task, 2, false);
  fixed.Reward(NeighbourhoodKind::kBlocking, 10, 200);
  EXPECT_EQ(fixed.weights()[0], 1.0);
}

// Every neighbourhood kind alone, and all three adaptively: the repaired plan is valid, replays,
// is never worse than the first, and the gains of the kinds add up to the improvement.
TEST(SippPlanner, EveryRepairKindKeepsThePlanValidAndNeverWorse) {
  const Map map = RoadMap300();
  auto sp = std::make_shared<const ShortestPaths>(map.graph);
  const Task task = GenerateTask(map.graph->NumNodes(), 40, 7, 2);
  for (uint32_t kinds : {1u, 2u, 4u, 0u}) {
    PlannerOptions o;
    o.horizon = DefaultMaxSteps(*sp);
    o.max_iterations = 150;
    o.patience = 1000;
    o.time_budget_ms = 1e9;  // the iteration limit decides: deterministic
    o.neighbourhood_kinds = kinds;
    const PlannerResult r = SippPlanner(sp, o).Plan(task);
    ASSERT_TRUE(r.solved());
    const CheckResult check = CheckPaths(*map.graph, task, r.paths, CheckOptions{true, true});
    EXPECT_TRUE(check.ok) << check.Summary();
    EXPECT_EQ(PathsCost(r.paths), r.cost);
    EXPECT_GE(r.cost, r.lower_bound);
    EXPECT_LE(r.cost, r.first_cost);
    int gain = 0, repairs = 0;
    for (int k = 0; k < kNumNeighbourhoodKinds; ++k) {
      gain += r.kind_gain[k];
      repairs += r.kind_repairs[k];
      if (kinds != 0 && !((kinds >> k) & 1u)) {
        EXPECT_EQ(r.kind_repairs[k], 0);
      }
    }
    EXPECT_EQ(gain, r.first_cost - r.cost);
    EXPECT_EQ(repairs, r.repairs);
    if (r.cost > r.lower_bound) {
      EXPECT_EQ(r.attempts - 2 + r.repairs, 150);
    }
    ExpectReplays(map.graph, task, r.paths, true, o.horizon);
  }
}

}  // namespace
}  // namespace skylane
