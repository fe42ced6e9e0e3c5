// Bounded-suboptimal CBS (focal search): cost within weight x the exact optimum, a proven lower
// bound at or below the optimum, and plans the path checker accepts and the world replays.
#include "common/solver/focal_cbs.h"

#include <gtest/gtest.h>

#include "common/maps/map_file.h"
#include "common/policy/episode_runner.h"
#include "common/policy/plan_policy.h"
#include "common/solver/optimal_solver.h"
#include "graph_fixtures.h"
#include "plan_replay.h"

namespace skylane {
namespace {

using testing_fixtures::ExpectReplays;
using testing_fixtures::MakeGraph;

TEST(FocalCbs, RejectsAWeightBelowOne) {
  auto sp = std::make_shared<const ShortestPaths>(MakeGraph(2, {{0, 1, 1.0}}));
  FocalOptions o;
  o.weight = 0.9;
  EXPECT_THROW(FocalCbs(sp, o), std::invalid_argument);
}

TEST(FocalCbs, CorridorWithASidingIsSolvedAtTheOptimumWithWeightOne) {
  // 0-1-2-3-4 with a siding 2-5; two drones face each other.
  auto g = MakeGraph(6, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {3, 4, 1.0}, {2, 5, 1.0}});
  auto sp = std::make_shared<const ShortestPaths>(g);
  const Task task{{0, 4}, {4, 0}};
  const SolveResult exact = OptimalSolver(sp).Solve(task);
  ASSERT_TRUE(exact.solved());
  FocalOptions o;
  o.weight = 1.0;
  const FocalResult r = FocalCbs(sp, o).Solve(task);
  ASSERT_TRUE(r.solved()) << r.message;
  EXPECT_EQ(r.cost, exact.cost);
  EXPECT_EQ(r.lower_bound, exact.cost);
  const CheckResult c = CheckPaths(*g, task, r.paths);
  EXPECT_TRUE(c.ok) << c.Summary();
}

TEST(FocalCbs, WithinTheWeightOfTheOptimumOnAobaTasks) {
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  const OptimalSolver exact(sp);
  int compared = 0;
  for (double w : {1.0, 1.02, 1.2}) {
    FocalOptions o;
    o.weight = w;
    o.time_limit_ms = 5000.0;
    o.incumbent_ms = w == 1.02 ? 0.0 : 20.0;  // the search alone, and with the planner's plan
    const FocalCbs focal(sp, o);
    for (uint64_t ep = 0; ep < 30; ++ep) {
      const Task task = GenerateTask(m.graph->NumNodes(), 4, 21, ep);
      const SolveResult opt = exact.Solve(task);
      const FocalResult r = focal.Solve(task);
      if (!opt.solved() || !r.solved()) continue;
      ++compared;
      EXPECT_LE(r.lower_bound, opt.cost) << "episode " << ep;
      EXPECT_GE(r.cost, opt.cost) << "episode " << ep;
      EXPECT_LE(r.cost, w * opt.cost + 1e-9) << "episode " << ep << " w " << w;
      EXPECT_LE(r.cost, w * r.lower_bound + 1e-9) << "episode " << ep << " w " << w;
      const CheckResult c = CheckPaths(*m.graph, task, r.paths);
      EXPECT_TRUE(c.ok) << c.Summary();
      ExpectReplays(m.graph, task, r.paths, true, DefaultMaxSteps(*sp));
    }
  }
  EXPECT_GE(compared, 80);  // most of the 3 x 30 tasks are solved by both
}

// A task whose bound is not proven within the limit is still flown when a collision-free plan
// exists: the incumbent (from the start, or planned with the fallback budget), with its proven
// suboptimality cost / bound. Without incumbent and fallback nothing is flown (method none).
TEST(FocalCbs, FliesTheIncumbentWhenTheLimitIsHitBeforeTheBoundIsProven) {
  const Map m = LoadMap(ResolveMapPath("aoba43"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  const int max_steps = DefaultMaxSteps(*sp);
  for (const bool from_start : {true, false}) {
    FocalOptions o;
    o.weight = 1.0;        // only the optimum is proven: a costlier incumbent never is
    o.max_high_nodes = 1;  // and the search ends at the root
    o.horizon = max_steps;
    o.incumbent_ms = from_start ? 20.0 : 0.0;  // else the fallback plans it at the limit
    FocalOptions none = o;
    none.incumbent_ms = 0.0;
    none.fallback_ms = 0.0;
    int flown_unproven = 0;
    for (uint64_t ep = 0; ep < 10; ++ep) {
      const Task task = GenerateTask(m.graph->NumNodes(), 10, 1, ep);
      const FocalResult r = FocalCbs(sp, o).Solve(task);
      if (r.solved()) continue;
      EXPECT_EQ(r.status, SolveStatus::kLimit) << "episode " << ep;
      ASSERT_TRUE(r.has_plan()) << "episode " << ep << ": " << r.message;
      ++flown_unproven;
      EXPECT_EQ(r.method, "incumbent");
      EXPECT_EQ(r.cost, r.incumbent_cost);
      EXPECT_GT(r.lower_bound, 0);
      EXPECT_GE(r.cost, r.lower_bound);
      EXPECT_DOUBLE_EQ(r.ProvenSuboptimality(), static_cast<double>(r.cost) / r.lower_bound);
      EXPECT_GT(r.ProvenSuboptimality(), o.weight);  // not proven within the weight
      const CheckResult c = CheckPaths(*m.graph, task, r.paths);
      EXPECT_TRUE(c.ok) << c.Summary();
      ExpectReplays(m.graph, task, r.paths, true, max_steps);  // every drone arrives
      const FocalResult bare = FocalCbs(sp, none).Solve(task);
      EXPECT_FALSE(bare.has_plan());
      EXPECT_EQ(bare.method, "none");
      EXPECT_EQ(bare.ProvenSuboptimality(), 0.0);
    }
    EXPECT_GE(flown_unproven, 3) << "from_start " << from_start;
  }
}

}  // namespace
}  // namespace skylane
