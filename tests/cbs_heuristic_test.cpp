// The CBS pairwise heuristic: the weighted vertex cover, two-drone sub-solves equal to the exact
// optimum (and never above it when cut short), and an admissible h on real tasks.
#include "common/solver/cbs_heuristic.h"

#include <gtest/gtest.h>

#include "common/maps/map_file.h"
#include "common/solver/optimal_solver.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

using cbs::MinWeightedVertexCover;
using testing_fixtures::MakeGraph;

TEST(MinWeightedVertexCover, HandCheckedGraphs) {
  EXPECT_EQ(MinWeightedVertexCover(3, {}), 0);
  EXPECT_EQ(MinWeightedVertexCover(2, {{0, 1, 4}}), 4);
  // A path a-b-c: b takes the larger weight and covers both.
  EXPECT_EQ(MinWeightedVertexCover(3, {{0, 1, 3}, {1, 2, 5}}), 5);
  // A triangle of 2s: x = (1, 1, 1).
  EXPECT_EQ(MinWeightedVertexCover(3, {{0, 1, 2}, {1, 2, 2}, {0, 2, 2}}), 3);
  // A star of 1s around 0, plus a separate edge of 7.
  EXPECT_EQ(MinWeightedVertexCover(6, {{0, 1, 1}, {0, 2, 1}, {0, 3, 1}, {4, 5, 7}}), 8);
  // A 4-cycle of weights 3, 1, 3, 1: x = (3, 0, 3, 0); the two disjoint 3s need 6 anyway.
  EXPECT_EQ(MinWeightedVertexCover(4, {{0, 1, 3}, {1, 2, 1}, {2, 3, 3}, {3, 0, 1}}), 6);
  // Weights 0 or below are no edges.
  EXPECT_EQ(MinWeightedVertexCover(2, {{0, 1, 0}}), 0);
}

TEST(SolvePair, CorridorWithASidingNeedsTheDetour) {
  // 0-1-2 with a siding 1-3: one drone ducks, the other waits: 7 against 2 + 2 alone.
  auto g = MakeGraph(4, {{0, 1, 1}, {1, 2, 1}, {1, 3, 1}});
  const ShortestPaths sp(g);
  for (bool vanish : {true, false}) {
    const cbs::PairBound pb = cbs::SolvePair(sp, 0, 2, 2, 0, {}, {}, vanish, 1000, 100000);
    EXPECT_TRUE(pb.exact);
    EXPECT_FALSE(pb.infeasible);
    EXPECT_EQ(pb.individual, 4);
    EXPECT_EQ(pb.joint, 7);
    EXPECT_EQ(pb.Weight(), 3);
  }
  // Without the siding the two cannot pass each other: CBS cannot prove that (its tree is
  // infinite), so it stops at its node limit with a bound, not a solution.
  auto line = MakeGraph(3, {{0, 1, 1}, {1, 2, 1}});
  const ShortestPaths line_sp(line);
  const cbs::PairBound stuck = cbs::SolvePair(line_sp, 0, 2, 2, 0, {}, {}, true, 100, 100000);
  EXPECT_FALSE(stuck.exact);
  EXPECT_GE(stuck.joint, stuck.individual);
}

TEST(SolvePair, EqualsTheExactOptimumAndStaysBelowItWhenCutShort) {
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  SolverOptions o;
  o.pairwise_heuristic = false;
  const OptimalSolver exact(sp, o);
  int dependent = 0, exact_count = 0;
  for (uint64_t ep = 0; ep < 40; ++ep) {
    const Task task = GenerateTask(m.graph->NumNodes(), 2, 33, ep);
    const SolveResult opt = exact.Solve(task);
    ASSERT_TRUE(opt.solved());
    const cbs::PairBound full = cbs::SolvePair(*sp, task.starts[0], task.goals[0], task.starts[1],
                                               task.goals[1], {}, {}, true, 2000, 10000000);
    // (CBS alone may explode on a corridor symmetry; then its bound stays at or below.)
    if (full.exact) {
      ++exact_count;
      EXPECT_EQ(full.joint, opt.cost) << "episode " << ep;
    } else {
      EXPECT_LE(full.joint, opt.cost) << "episode " << ep;
    }
    for (int64_t nodes : {0, 1, 3}) {
      const cbs::PairBound cut = cbs::SolvePair(*sp, task.starts[0], task.goals[0], task.starts[1],
                                                task.goals[1], {}, {}, true, nodes, 10000000);
      EXPECT_LE(cut.joint, opt.cost) << "episode " << ep << " nodes " << nodes;
      EXPECT_GE(cut.joint, cut.individual);
    }
    if (full.Weight() > 0) ++dependent;
  }
  EXPECT_GE(exact_count, 35);
  EXPECT_GE(dependent, 3);  // some of the pairs do get in each other's way
}

TEST(PairwiseHeuristic, RootValueNeverExceedsTheOptimumMinusTheIndividualCosts) {
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  SolverOptions o;
  o.pairwise_heuristic = false;  // the reference optimum without the heuristic under test
  const OptimalSolver exact(sp, o);
  int positive = 0;
  for (uint64_t ep = 0; ep < 30; ++ep) {
    const Task task = GenerateTask(m.graph->NumNodes(), 4, 34, ep);
    const SolveResult opt = exact.Solve(task);
    if (!opt.solved()) continue;
    // The root: every drone on a shortest path (the exact solver's root plans).
    std::vector<cbs::Timeline> tls;
    int sum = 0;
    for (int i = 0; i < task.NumDrones(); ++i) {
      cbs::Plan plan;
      cbs::AgentConstraints none;
      none.num_nodes = m.graph->NumNodes();
      cbs::LowLevelStats low;
      low.budget = 1000000;
      const cbs::ConflictTable cat(m.graph->NumNodes(), {}, true);
      ASSERT_TRUE(cbs::PlanAgent(*sp, task.starts[i], task.goals[i], none, cat, true, &low, &plan));
      sum += cbs::Arrival(plan);
      tls.push_back(cbs::MakeTimeline(plan, task.starts[i], task.goals[i]));
    }
    cbs::PairwiseHeuristic h(*sp, task, true, nullptr);
    const auto v = h.Evaluate(std::vector<std::vector<cbs::Constraint>>(task.NumDrones()), tls);
    EXPECT_FALSE(v.infeasible);
    EXPECT_LE(sum + v.h, opt.cost) << "episode " << ep;
    if (v.h > 0) ++positive;
    // A second evaluation is answered from the cache.
    const int64_t solves = h.stats().sub_solves;
    EXPECT_EQ(h.Evaluate(std::vector<std::vector<cbs::Constraint>>(task.NumDrones()), tls).h, v.h);
    EXPECT_EQ(h.stats().sub_solves, solves);
  }
  EXPECT_GE(positive, 3);
}

}  // namespace
}  // namespace skylane
