// The fleet planner with several threads: the first plan is the single-thread one, the parallel
// repair rounds give valid plans (path checker and world replay) that are reproducible for a seed
// and a thread count and never costlier than the first plan; the merge's validity check
// (ReservationTable::PathFree); and the single thread skipping the second first order once the
// budget is spent.
#include <gtest/gtest.h>

#include "common/maps/map_generator.h"
#include "common/policy/episode_runner.h"
#include "common/policy/plan_policy.h"
#include "common/solver/sipp_planner.h"
#include "graph_fixtures.h"
#include "plan_replay.h"

namespace skylane {
namespace {

using testing_fixtures::ExpectReplays;
using testing_fixtures::MakeGraph;

Map RoadMap(int nodes) {
  GenerateOptions go;
  go.kind = MapKind::kRoad;
  go.nodes = nodes;
  go.seed = 3;
  return GenerateMap(go);
}

bool SamePaths(const std::vector<TimedPath>& a, const std::vector<TimedPath>& b) {
  if (a.size() != b.size()) return false;
  for (size_t d = 0; d < a.size(); ++d) {
    if (a[d].states != b[d].states) return false;
  }
  return true;
}

TEST(ReservationTable, PathFreeSeesNodesAndHeadOnFlights) {
  // 0 -(3 steps)- 1 -(1)- 2
  auto g = MakeGraph(3, {{0, 1, 3}, {1, 2, 1}});
  ReservationTable table(*g);
  // reserved: AT 1 at times 0..2, flies 1 -> 0 during steps 2..4, AT 0 at 5
  TimedPath p;
  for (int t = 0; t <= 2; ++t) p.states.push_back({1, kNoNode, 0, 0});
  p.states.push_back({1, 0, 1, 3});
  p.states.push_back({1, 0, 2, 3});
  p.states.push_back({0, kNoNode, 0, 0});
  table.Reserve(p, false);
  auto path = [](std::vector<Position> s) { return TimedPath{std::move(s), false}; };
  // 0 -> 1 leaving at 0: head-on with the reserved flight over steps 2..4
  const TimedPath head_on =
      path({{0, kNoNode, 0, 0}, {0, 1, 1, 3}, {0, 1, 2, 3}, {1, kNoNode, 0, 0}});
  EXPECT_FALSE(table.PathFree(head_on, false));
  // 2 -> 1 arriving at 1 while the reserved drone is AT 1
  EXPECT_FALSE(table.PathFree(path({{2, kNoNode, 0, 0}, {1, kNoNode, 0, 0}}), false));
  // 2 -> 1 arriving at 3, after it left: free; parked at 1 forever is free too (nobody comes)
  const TimedPath later =
      path({{2, kNoNode, 0, 0}, {2, kNoNode, 0, 0}, {2, kNoNode, 0, 0}, {1, kNoNode, 0, 0}});
  EXPECT_TRUE(table.PathFree(later, false));
  EXPECT_TRUE(table.PathFree(later, true));
  // waiting at 0 until after time 5 collides with the arrival there
  std::vector<Position> wait(7, Position{0, kNoNode, 0, 0});
  EXPECT_FALSE(table.PathFree(path(wait), false));
  table.Clear();
  EXPECT_TRUE(table.PathFree(head_on, false));
  EXPECT_TRUE(table.PathFree(path(wait), false));
}

PlannerOptions Deterministic(const ShortestPaths& sp, int threads, int iterations) {
  PlannerOptions o;
  o.horizon = DefaultMaxSteps(sp);
  o.max_iterations = iterations;
  o.patience = 1000000;
  o.time_budget_ms = 1e9;  // the iteration limit decides: deterministic
  o.threads = threads;
  o.round_expansions = 3000;  // several rounds in the test's few iterations
  return o;
}

// With 2 and 3 threads: the same first plan as one thread, valid repaired plans no costlier than
// it (replayed in the world without a collision), the same paths when planned again, several
// rounds with merged results, and exactly the iteration limit of repairs.
TEST(SippPlannerThreads, ValidReproducibleAndNoCostlierThanTheFirstPlan) {
  const Map map = RoadMap(1000);
  auto sp = std::make_shared<const ShortestPaths>(map.graph);
  for (uint64_t episode : {0, 1}) {
    const Task task = GenerateTask(map.graph->NumNodes(), 120, 11, episode);
    const PlannerResult one = SippPlanner(sp, Deterministic(*sp, 1, 0)).Plan(task);
    ASSERT_TRUE(one.solved());
    for (int threads : {2, 3}) {
      SCOPED_TRACE(testing::Message() << "episode " << episode << ", threads " << threads);
      const PlannerOptions o = Deterministic(*sp, threads, 60);
      const PlannerResult r = SippPlanner(sp, o).Plan(task);
      ASSERT_TRUE(r.solved());
      EXPECT_EQ(r.threads, threads);
      EXPECT_EQ(r.first_cost, one.first_cost);
      EXPECT_LE(r.cost, one.first_cost);
      EXPECT_LT(r.cost, r.first_cost);  // the rounds found something on these fleets
      EXPECT_EQ(PathsCost(r.paths), r.cost);
      EXPECT_GE(r.cost, r.lower_bound);
      EXPECT_EQ(r.repairs, 60);
      EXPECT_GT(r.rounds, 1);
      EXPECT_GT(r.merged, 0);
      const CheckResult check = CheckPaths(*map.graph, task, r.paths, CheckOptions{true, true});
      EXPECT_TRUE(check.ok) << check.Summary();
      ExpectReplays(map.graph, task, r.paths, true, o.horizon);
      const PlannerResult again = SippPlanner(sp, o).Plan(task);
      EXPECT_EQ(again.cost, r.cost);
      EXPECT_EQ(again.rounds, r.rounds);
      EXPECT_EQ(again.merged, r.merged);
      EXPECT_EQ(again.expansions, r.expansions);
      EXPECT_TRUE(SamePaths(again.paths, r.paths));
    }
  }
}

// Parked drones (no vanishing at the goal) with threads: still valid and replayed.
TEST(SippPlannerThreads, ParkingAtTheGoalStaysValid) {
  const Map map = RoadMap(300);
  auto sp = std::make_shared<const ShortestPaths>(map.graph);
  const Task task = GenerateTask(map.graph->NumNodes(), 40, 7, 1);
  PlannerOptions o = Deterministic(*sp, 2, 40);
  o.vanish_at_goal = false;
  const PlannerResult r = SippPlanner(sp, o).Plan(task);
  ASSERT_TRUE(r.solved());
  EXPECT_LE(r.cost, r.first_cost);
  const CheckResult check = CheckPaths(*map.graph, task, r.paths, CheckOptions{false, true});
  EXPECT_TRUE(check.ok) << check.Summary();
  ExpectReplays(map.graph, task, r.paths, false, o.horizon);
}

// One thread and no budget: when the decreasing order plans every drone, the increasing one is
// not planned (one attempt); with budget both are (two attempts) and the cheaper is the first
// plan.
TEST(SippPlannerThreads, OneThreadSkipsTheSecondOrderWithoutBudget) {
  const Map map = RoadMap(300);
  auto sp = std::make_shared<const ShortestPaths>(map.graph);
  const Task task = GenerateTask(map.graph->NumNodes(), 40, 7, 2);
  PlannerOptions o = Deterministic(*sp, 1, 0);
  const PlannerResult both = SippPlanner(sp, o).Plan(task);
  o.time_budget_ms = 0.0;
  const PlannerResult first = SippPlanner(sp, o).Plan(task);
  ASSERT_TRUE(both.solved());
  ASSERT_TRUE(first.solved());
  EXPECT_EQ(both.attempts, 2);
  EXPECT_EQ(first.attempts, 1);
  EXPECT_LE(both.cost, first.cost);
  // two threads plan both orders side by side whatever the budget
  o.threads = 2;
  const PlannerResult two = SippPlanner(sp, o).Plan(task);
  EXPECT_EQ(two.attempts, 2);
  EXPECT_EQ(two.first_cost, both.first_cost);
  EXPECT_TRUE(SamePaths(two.paths, both.paths));
}

}  // namespace
}  // namespace skylane
