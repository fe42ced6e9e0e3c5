// The optimal solver: equal to a brute-force joint search on tiny instances (both goal modes,
// CBS alone, joint A* alone and the default hand-over), plans pass the checker and replay in
// the world, range constraints on long edges, and clean "no solution within the limit".
#include "common/solver/optimal_solver.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <thread>

#include "common/maps/map_file.h"
#include "common/maps/map_generator.h"
#include "common/policy/episode_runner.h"
#include "common/policy/plan_policy.h"
#include "common/solver/joint_search.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

using testing_fixtures::MakeGraph;

// Tiny maps: a corridor with a siding and multi-step edges, a cycle, generated near-grids.
std::vector<std::shared_ptr<const Graph>> TinyMaps() {
  std::vector<std::shared_ptr<const Graph>> maps;
  maps.push_back(MakeGraph(6, {{0, 1, 1}, {1, 2, 2}, {2, 3, 1}, {3, 4, 3}, {2, 5, 1}}));
  maps.push_back(MakeGraph(5, {{0, 1, 2}, {1, 2, 1}, {2, 3, 3}, {3, 4, 1}, {4, 0, 2}}));
  for (uint64_t seed : {3, 4}) {
    GenerateOptions o;
    o.nodes = 6;
    o.seed = seed;
    o.spacing = 10.0;
    o.step_length = 5.0;  // edges of 1..3 steps
    maps.push_back(GenerateMap(o).graph);
  }
  return maps;
}

struct Case {
  std::shared_ptr<const Graph> graph;
  Task task;
  bool vanish;
};

std::vector<Case> TinyCases() {
  std::vector<Case> cases;
  int m = 0;
  for (const auto& g : TinyMaps()) {
    for (bool vanish : {true, false}) {
      for (int drones : {2, 3}) {
        for (uint64_t ep = 0; ep < 4; ++ep) {
          cases.push_back({g, GenerateTask(g->NumNodes(), drones, 100 + m, ep), vanish});
        }
      }
    }
    ++m;
  }
  return cases;
}

// allowed_limits: how many feasible cases may end at the node limit instead (CBS alone explodes
// on some stay-at-goal target conflicts; that is why the default hands over to joint A*).
void ExpectMatchesBruteForce(const SolverOptions& base, const char* label, int allowed_limits) {
  int solved = 0, infeasible = 0, limits = 0;
  for (const Case& c : TinyCases()) {
    const JointSearchResult brute = JointOptimalCost(*c.graph, c.task, c.vanish);
    ASSERT_FALSE(brute.limit);
    SolverOptions o = base;
    o.vanish_at_goal = c.vanish;
    const OptimalSolver solver(std::make_shared<const ShortestPaths>(c.graph), o);
    const SolveResult r = solver.Solve(c.task);
    if (!brute.solved) {
      ++infeasible;
      EXPECT_FALSE(r.solved()) << label;
      EXPECT_TRUE(r.paths.empty());
      continue;
    }
    if (r.status == SolveStatus::kLimit && limits < allowed_limits) {
      ++limits;
      continue;
    }
    ASSERT_TRUE(r.solved()) << label << ": " << r.message << " vanish=" << c.vanish;
    EXPECT_EQ(r.cost, brute.cost) << label << " vanish=" << c.vanish;
    const CheckResult check = CheckPaths(*c.graph, c.task, r.paths, CheckOptions{c.vanish, true});
    EXPECT_TRUE(check.ok) << check.Summary();
    EXPECT_EQ(PathsCost(r.paths), r.cost);
    ++solved;
  }
  EXPECT_GT(solved, 40);
  EXPECT_GT(infeasible, 0);  // stay-at-goal makes some tiny tasks impossible
}

TEST(JointSearch, HandCheckedCorridorWithASiding) {
  // 0-1-2 with a siding 1-3; drone 0: 0 -> 2, drone 1: 2 -> 0. One drone ducks into 3 (4 steps:
  // x-1-3-1-y) and the other waits one step (3 steps) = 7, in both goal modes. Nothing cheaper:
  // the non-ducking drone cannot skip the wait, since drone 1's goal is drone 0's start, so drone
  // 0 must be gone from 0 before drone 1 arrives, and a swap on an edge is a collision.
  auto g = MakeGraph(4, {{0, 1, 1}, {1, 2, 1}, {1, 3, 1}});
  const Task task{{0, 2}, {2, 0}};
  for (bool vanish : {true, false}) {
    const JointSearchResult brute = JointOptimalCost(*g, task, vanish);
    ASSERT_TRUE(brute.solved);
    EXPECT_EQ(brute.cost, 7);
    SolverOptions o;
    o.vanish_at_goal = vanish;
    EXPECT_EQ(OptimalSolver(std::make_shared<const ShortestPaths>(g), o).Solve(task).cost, 7);
  }
  // Without the siding nobody can pass: no joint plan at all.
  auto line = MakeGraph(3, {{0, 1, 1}, {1, 2, 1}});
  const JointSearchResult none = JointOptimalCost(*line, task, true);
  EXPECT_FALSE(none.solved);
  EXPECT_FALSE(none.limit);
}

TEST(OptimalSolver, CbsEqualsBruteForceOnTinyInstances) {
  SolverOptions o;
  o.joint_max_drones = 0;   // CBS only
  o.max_high_nodes = 5000;  // infeasible stay-at-goal tasks end at the limit
  ExpectMatchesBruteForce(o, "cbs", 4);
}

TEST(OptimalSolver, JointAStarEqualsBruteForceOnTinyInstances) {
  SolverOptions o;
  o.cbs_nodes_before_joint = 0;  // joint A* straight away
  ExpectMatchesBruteForce(o, "joint", 0);
}

TEST(OptimalSolver, DefaultEqualsBruteForceOnTinyInstances) {
  ExpectMatchesBruteForce(SolverOptions{}, "default", 0);
}

TEST(OptimalSolver, RangeConstraintsKeepLongHeadOnEdgesCheap) {
  // 3 -(1)- 0 ==(20 steps)== 1 -(1)- 4, siding 0 -(1)- 2: the drones meet on the long edge.
  auto g = MakeGraph(5, {{0, 1, 20}, {0, 2, 1}, {3, 0, 1}, {1, 4, 1}});
  const Task task{{3, 4}, {4, 2}};
  SolverOptions o;
  o.joint_max_drones = 0;
  const OptimalSolver solver(std::make_shared<const ShortestPaths>(g), o);
  const SolveResult r = solver.Solve(task);
  ASSERT_TRUE(r.solved()) << r.message;
  EXPECT_LT(r.high_expanded, 20);  // one-step edge constraints would need dozens of nodes
  EXPECT_EQ(r.cost, JointOptimalCost(*g, task, true).cost);
  EXPECT_EQ(r.method, "cbs");
}

TEST(OptimalSolver, PlansPassTheCheckerAndReplayInTheWorld) {
  for (const char* name : {"near-grid9", "aoba18", "aoba43"}) {
    const Map m = LoadMap(ResolveMapPath(name));
    auto sp = std::make_shared<const ShortestPaths>(m.graph);
    for (bool vanish : {true, false}) {
      SolverOptions o;
      o.vanish_at_goal = vanish;
      const OptimalSolver solver(sp, o);
      World w(m.graph, WorldConfig{vanish, CollisionMode::kEndEpisode, 1000});
      for (uint64_t ep = 0; ep < 15; ++ep) {
        const Task task = GenerateTask(m.graph->NumNodes(), 3, 9, ep);
        const SolveResult r = solver.Solve(task);
        if (!vanish && !r.solved()) continue;  // a parked drone may cut another off
        ASSERT_TRUE(r.solved()) << name << " ep " << ep << ": " << r.message;
        EXPECT_GE(r.high_expanded, 1);
        EXPECT_GE(r.low_expansions, 1);
        EXPECT_GE(r.ms, 0.0);
        const CheckResult check = CheckPaths(*m.graph, task, r.paths, CheckOptions{vanish, true});
        ASSERT_TRUE(check.ok) << check.Summary();
        std::vector<PlanPolicy> plans;
        for (const TimedPath& p : r.paths) plans.emplace_back(p);
        std::vector<Policy*> ps;
        for (auto& p : plans) ps.push_back(&p);
        PathRecorder rec;
        EpisodeOptions eo;
        eo.recorder = &rec;
        const EpisodeStats s = RunEpisode(w, task, ps, eo);
        EXPECT_TRUE(s.AllArrived());
        EXPECT_FALSE(s.collision);
        EXPECT_EQ(s.team_cost, r.cost);
        ASSERT_EQ(rec.paths().size(), r.paths.size());
        for (size_t i = 0; i < r.paths.size(); ++i) {
          EXPECT_EQ(rec.paths()[i].states, r.paths[i].states);
        }
      }
    }
  }
}

TEST(OptimalSolver, NoSolutionWithinTheLimitIsReportedCleanly) {
  // Stay at goal on 0-1-2: drone 0 parks at 1, which drone 1 (2 -> 0) must cross. Impossible.
  auto g = MakeGraph(3, {{0, 1, 1}, {1, 2, 1}});
  const Task task{{0, 2}, {1, 0}};
  SolverOptions o;
  o.vanish_at_goal = false;
  o.joint_max_drones = 0;
  o.max_high_nodes = 300;
  const SolveResult limited =
      OptimalSolver(std::make_shared<const ShortestPaths>(g), o).Solve(task);
  EXPECT_EQ(limited.status, SolveStatus::kLimit);
  EXPECT_FALSE(limited.solved());
  EXPECT_TRUE(limited.paths.empty());
  EXPECT_FALSE(limited.message.empty());
  EXPECT_EQ(limited.high_expanded, 300);
  // The joint search proves it impossible.
  o.joint_max_drones = 3;
  o.cbs_nodes_before_joint = 10;
  const SolveResult proved = OptimalSolver(std::make_shared<const ShortestPaths>(g), o).Solve(task);
  EXPECT_EQ(proved.status, SolveStatus::kInfeasible);
  // With vanishing drones the same task is easy.
  o.vanish_at_goal = true;
  EXPECT_TRUE(OptimalSolver(std::make_shared<const ShortestPaths>(g), o).Solve(task).solved());
}

TEST(OptimalSolver, UnreachableGoalIsInfeasible) {
  auto g = MakeGraph(4, {{0, 1, 1}, {2, 3, 1}});
  const SolveResult r2 =
      OptimalSolver(std::make_shared<const ShortestPaths>(g)).Solve(Task{{0, 2}, {3, 1}});
  EXPECT_EQ(r2.status, SolveStatus::kInfeasible);
}

TEST(OptimalSolver, EveryThreeDroneEpisodeOnTheShippedMapsIsSolved) {
  for (const char* name : {"near-grid9", "aoba18", "near-grid20", "aoba43"}) {
    const Map m = LoadMap(ResolveMapPath(name));
    const OptimalSolver solver(std::make_shared<const ShortestPaths>(m.graph));
    for (uint64_t ep = 0; ep < 100; ++ep) {
      const SolveResult r = solver.Solve(GenerateTask(m.graph->NumNodes(), 3, 1, ep));
      EXPECT_TRUE(r.solved()) << name << " ep " << ep << ": " << r.message;
    }
  }
}

TEST(OptimalSolver, PairwiseHeuristicSolvesAFormerlyUnsolvedSixDroneAoba18Task) {
  // Seeded aoba18 x 6, seed 1, episode 26: plain CBS gave up at its 100,000-node default
  // limit; with the pairwise heuristic it is proved within a few hundred nodes.
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  const Task task = GenerateTask(m.graph->NumNodes(), 6, 1, 26);
  ASSERT_EQ(task.starts, (std::vector<NodeId>{15, 5, 16, 2, 4, 9}));
  const SolveResult r = OptimalSolver(sp).Solve(task);
  ASSERT_TRUE(r.solved()) << r.message;
  EXPECT_EQ(r.cost, 253);
  EXPECT_LT(r.high_expanded, 5000);
  const CheckResult check = CheckPaths(*m.graph, task, r.paths);
  EXPECT_TRUE(check.ok) << check.Summary();
  SolverOptions plain;
  plain.pairwise_heuristic = false;
  plain.max_high_nodes = 2000;
  EXPECT_EQ(OptimalSolver(sp, plain).Solve(task).status, SolveStatus::kLimit);
}

TEST(OptimalSolver, PairwiseHeuristicKeepsTheOptimumOnAobaTasks) {
  // CBS alone (no joint A*) with and without the heuristic: the same optimum wherever both
  // prove one (exactness on tiny instances is the brute-force comparison above).
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  SolverOptions with;
  with.joint_max_drones = 0;
  with.max_high_nodes = 3000;
  SolverOptions without = with;
  without.pairwise_heuristic = false;
  int compared = 0;
  for (uint64_t ep = 0; ep < 20; ++ep) {
    const Task task = GenerateTask(m.graph->NumNodes(), 4, 7, ep);
    const SolveResult a = OptimalSolver(sp, with).Solve(task);
    const SolveResult b = OptimalSolver(sp, without).Solve(task);
    if (!a.solved() || !b.solved()) continue;
    ++compared;
    EXPECT_EQ(a.cost, b.cost) << "episode " << ep;
  }
  EXPECT_GE(compared, 15);
}

// The time limit counts CPU time of the solving thread, not wall clock: with a busy thread
// sharing its core (so it gets about half of the wall time), a solve given up at the limit has
// spent at least the limit in CPU time (a wall-clock limit stops it after about half of that).
// A limit that is not reached changes nothing: the same plan after the same expansions.
TEST(OptimalSolver, TheTimeLimitIsCpuTimeOfTheSolvingThread) {
  const Map m = LoadMap(ResolveMapPath("aoba43"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  const Task hard = GenerateTask(m.graph->NumNodes(), 10, 1, 0);  // > 100 ms of CPU
  SolverOptions o;
  o.time_limit_ms = 150.0;
  cpu_set_t one, saved;
  ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof saved, &saved), 0);
  CPU_ZERO(&one);
  CPU_SET(std::max(0, sched_getcpu()), &one);
  ASSERT_EQ(pthread_setaffinity_np(pthread_self(), sizeof one, &one), 0);
  std::atomic<bool> stop{false};
  std::thread busy([&] {
    pthread_setaffinity_np(pthread_self(), sizeof one, &one);
    volatile uint64_t x = 0;
    while (!stop.load(std::memory_order_relaxed)) x = x + 1;
  });
  const SolveResult r = OptimalSolver(sp, o).Solve(hard);
  stop = true;
  busy.join();
  pthread_setaffinity_np(pthread_self(), sizeof saved, &saved);
  ASSERT_EQ(r.status, SolveStatus::kLimit) << r.message;
  EXPECT_GE(r.cpu_ms, o.time_limit_ms);
  EXPECT_GE(r.ms, r.cpu_ms);  // wall clock includes the time the busy thread ran

  const Task easy = GenerateTask(m.graph->NumNodes(), 10, 1, 1);  // well under 100 ms
  SolverOptions unlimited;
  SolverOptions generous;
  generous.time_limit_ms = 1e9;
  const SolveResult a = OptimalSolver(sp, unlimited).Solve(easy);
  const SolveResult b = OptimalSolver(sp, generous).Solve(easy);
  ASSERT_TRUE(a.solved());
  ASSERT_TRUE(b.solved());
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.high_expanded, b.high_expanded);
  EXPECT_EQ(a.low_expansions, b.low_expansions);
}

}  // namespace
}  // namespace skylane
