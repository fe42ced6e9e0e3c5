// The best response of one drone among search drones: exact on a brute-forced tiny case, never
// worse than flying the search module itself, replayable, and the shortest path when alone.
#include "common/solver/best_response.h"

#include <gtest/gtest.h>

#include <functional>
#include <limits>

#include "common/core/task.h"
#include "common/learn/dqn_policy.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/policy/search_policy.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

using testing_fixtures::MakeGraph;

// A shipped map with its shortest paths, the search module and a world at the default limit.
struct ShippedSetup {
  Map map;
  std::shared_ptr<const ShortestPaths> paths;
  SearchPolicy search;
  WorldConfig wc;
  explicit ShippedSetup(const std::string& name)
      : map(LoadMap(std::string(SKYLANE_MAPS_DIR) + "/" + name + ".json")),
        paths(std::make_shared<const ShortestPaths>(map.graph)),
        search(paths) {
    wc.max_steps = DefaultMaxSteps(*paths);
  }
  World NewWorld() const { return World(map.graph, wc); }
};

// Every action sequence of drone 0 up to `depth` steps, the others on `policies`: the least team
// cost of a run where all arrive without a collision (max int when none within the depth).
int BruteForce(const World& w, std::span<Policy* const> policies, int depth) {
  if (w.done()) {
    return w.terminated() && w.arrived() == w.NumDrones() && w.total_collisions() == 0
               ? w.team_cost()
               : std::numeric_limits<int>::max();
  }
  if (depth == 0) return std::numeric_limits<int>::max();
  std::vector<NodeId> actions(w.NumDrones());
  for (int i = 1; i < w.NumDrones(); ++i) {
    actions[i] = w.drones()[i].Active() ? policies[i]->Act(Observe(w, i)) : kNoNode;
  }
  const DroneState& me = w.drones()[0];
  std::vector<NodeId> choices = {me.pos.OnEdge() ? me.pos.next : me.pos.node};
  if (me.Active() && !me.pos.OnEdge()) {
    for (const auto& nb : w.graph().Neighbors(me.pos.node)) choices.push_back(nb.node);
  }
  int best = std::numeric_limits<int>::max();
  for (NodeId a : choices) {
    World next = w;
    actions[0] = a;
    const StepResult r = next.Step(actions);
    if (r.collisions > 0) continue;
    best = std::min(best, BruteForce(next, policies, depth - 1));
  }
  return best;
}

TEST(BestResponse, MatchesBruteForceOnACorridorWithASiding) {
  // 0 - 1 - 2 - 3 - 4, siding 2 - 5; edges of 1 step (and one of 2 steps).
  auto g = MakeGraph(6, {{0, 1, 1}, {1, 2, 1}, {2, 3, 2}, {3, 4, 1}, {2, 5, 1}});
  auto paths = std::make_shared<const ShortestPaths>(g);
  SearchPolicy search(paths);
  WorldConfig wc;
  wc.max_steps = 30;
  World w(g, wc);
  int checked = 0;
  for (uint64_t k = 0; k < 40; ++k) {
    const Task task = GenerateTask(g->NumNodes(), 2, 5, k);
    w.Reset(task);
    std::vector<Policy*> policies = {nullptr, &search};
    const BestResponseResult r = SolveBestResponse(w, 0, policies, 100000);
    constexpr int kDepth = 8;
    const int brute = BruteForce(w, policies, kDepth);
    if (brute == std::numeric_limits<int>::max()) {
      // Nothing within the depth: the best response, if any, is a longer run.
      EXPECT_TRUE(!r.solved || static_cast<int>(r.actions.size()) > kDepth) << "task " << k;
      continue;
    }
    ASSERT_TRUE(r.solved) << "task " << k;
    EXPECT_EQ(r.team_cost, brute) << "task " << k;
    ++checked;
  }
  EXPECT_GT(checked, 30);
}

TEST(BestResponse, NeverWorseThanSearchAndReplaysOnNearGrid9) {
  ShippedSetup f("near-grid9");
  const Map& map = f.map;
  SearchPolicy& search = f.search;
  World w = f.NewWorld(), replay = f.NewWorld();
  int better = 0;
  for (uint64_t k = 0; k < 100; ++k) {
    const Task task = GenerateTask(map.graph->NumNodes(), 3, 1, k);
    std::vector<Policy*> all_search(3, &search);
    const EpisodeStats s = RunEpisode(replay, task, all_search);
    w.Reset(task);
    std::vector<Policy*> others = {nullptr, &search, &search};
    const BestResponseResult r = SolveBestResponse(w, 0, others, 200000);
    ASSERT_TRUE(r.solved) << "task " << k;
    if (s.AllArrived() && !s.collision) {
      EXPECT_LE(r.team_cost, s.team_cost) << "task " << k;
      better += r.team_cost < s.team_cost;
    }
    // Replaying the action sequence among live search drones gives the same run.
    ActionSequencePolicy learner(r.actions);
    std::vector<Policy*> mixed = {&learner, &search, &search};
    const EpisodeStats again = RunEpisode(replay, task, mixed);
    EXPECT_TRUE(again.AllArrived()) << "task " << k;
    EXPECT_EQ(again.team_cost, r.team_cost) << "task " << k;
  }
  EXPECT_GT(better, 5);  // the search module is not already a best response everywhere
}

// A frozen network as the other drones' policy (what they fly in MARL-SA rounds 2..): an untrained
// MLP with a small skip toward the search module's decision, so it neither is the search module
// nor flies at random.
std::unique_ptr<DqnPolicy> FrozenNetwork(const std::shared_ptr<const ShortestPaths>& paths,
                                         uint64_t seed) {
  auto search = std::make_shared<const SearchPolicy>(paths);
  auto encoder = std::make_shared<const Encoder>(search, ActionMask::kUnblocked, true);
  const int n = paths->graph().NumNodes();
  Mlp net({encoder->size(), 16, n}, seed);
  return std::make_unique<DqnPolicy>(std::move(net), encoder, 0.5, encoder->layout().hint());
}

TEST(BestResponse, AgainstAFrozenNetworkMatchesBruteForce) {
  auto g = MakeGraph(6, {{0, 1, 1}, {1, 2, 1}, {2, 3, 2}, {3, 4, 1}, {2, 5, 1}});
  auto paths = std::make_shared<const ShortestPaths>(g);
  const auto frozen = FrozenNetwork(paths, 11);
  SearchPolicy search(paths);
  WorldConfig wc;
  wc.max_steps = 30;
  World w(g, wc);
  int checked = 0, differs_from_search = 0;
  for (uint64_t k = 0; k < 40; ++k) {
    const Task task = GenerateTask(g->NumNodes(), 2, 7, k);
    w.Reset(task);
    std::vector<Policy*> policies = {nullptr, frozen.get()};
    differs_from_search += frozen->Act(Observe(w, 1)) != search.Act(Observe(w, 1));
    const BestResponseResult r = SolveBestResponse(w, 0, policies, 100000);
    constexpr int kDepth = 8;
    const int brute = BruteForce(w, policies, kDepth);
    if (brute == std::numeric_limits<int>::max()) {
      EXPECT_TRUE(!r.solved || static_cast<int>(r.actions.size()) > kDepth) << "task " << k;
      continue;
    }
    ASSERT_TRUE(r.solved) << "task " << k;
    EXPECT_EQ(r.team_cost, brute) << "task " << k;
    ++checked;
  }
  EXPECT_GT(checked, 15);             // the untrained network deadlocks some tasks within the depth
  EXPECT_GT(differs_from_search, 0);  // the network is not the search module in disguise
}

TEST(BestResponse, AgainstAFrozenNetworkNeverWorseThanTheNetworkItself) {
  ShippedSetup f("near-grid9");
  const auto frozen = FrozenNetwork(f.paths, 5);
  World w = f.NewWorld(), replay = f.NewWorld();
  int compared = 0, better = 0;
  for (uint64_t k = 0; k < 60; ++k) {
    const Task task = GenerateTask(f.map.graph->NumNodes(), 3, 2, k);
    std::vector<Policy*> all(3, frozen.get());
    const EpisodeStats team = RunEpisode(replay, task, all);
    w.Reset(task);
    std::vector<Policy*> others = {nullptr, frozen.get(), frozen.get()};
    const BestResponseResult r = SolveBestResponse(w, 0, others, 200000);
    if (team.AllArrived() && !team.collision) {
      ASSERT_TRUE(r.solved) << "task " << k;
      EXPECT_LE(r.team_cost, team.team_cost) << "task " << k;
      ++compared;
      better += r.team_cost < team.team_cost;
    }
    if (!r.solved) continue;
    ActionSequencePolicy learner(r.actions);
    std::vector<Policy*> mixed = {&learner, frozen.get(), frozen.get()};
    const EpisodeStats again = RunEpisode(replay, task, mixed);
    EXPECT_TRUE(again.AllArrived()) << "task " << k;
    EXPECT_EQ(again.team_cost, r.team_cost) << "task " << k;
  }
  EXPECT_GT(compared, 10);  // tasks the untrained team itself finishes
  EXPECT_GT(better, 3);
}

TEST(BestResponse, AloneItIsTheShortestPath) {
  ShippedSetup f("aoba18");
  const Map& map = f.map;
  const auto& paths = f.paths;
  World w = f.NewWorld();
  for (uint64_t k = 0; k < 20; ++k) {
    const Task task = GenerateTask(map.graph->NumNodes(), 1, 3, k);
    w.Reset(task);
    std::vector<Policy*> none = {nullptr};
    const BestResponseResult r = SolveBestResponse(w, 0, none, 100000);
    ASSERT_TRUE(r.solved);
    EXPECT_EQ(r.team_cost, paths->Distance(task.starts[0], task.goals[0])) << "task " << k;
  }
}

// A* (the shortest-path bound) against uniform-cost search: the same least team cost on every
// task, a replayable answer, and fewer states in all. `others` = search module or a frozen net.
void ExpectAStarMatchesUniformCost(const ShippedSetup& f, Policy* others, uint64_t seed, int tasks,
                                   double max_state_ratio) {
  World w = f.NewWorld(), replay = f.NewWorld();
  int64_t uniform_states = 0, astar_states = 0;
  int solved = 0;
  for (uint64_t k = 0; k < static_cast<uint64_t>(tasks); ++k) {
    const Task task = GenerateTask(f.map.graph->NumNodes(), 3, seed, k);
    w.Reset(task);
    std::vector<Policy*> policies = {nullptr, others, others};
    const BestResponseResult u = SolveBestResponse(w, 0, policies, 2000000);
    const BestResponseResult a = SolveBestResponse(w, 0, policies, 2000000, f.paths.get());
    ASSERT_FALSE(u.limit_hit || a.limit_hit) << "task " << k;
    ASSERT_EQ(a.solved, u.solved) << "task " << k;
    uniform_states += u.expanded;
    astar_states += a.expanded;
    if (!u.solved) continue;
    ++solved;
    EXPECT_EQ(a.team_cost, u.team_cost) << "task " << k;
    ActionSequencePolicy learner(a.actions);
    std::vector<Policy*> mixed = {&learner, others, others};
    const EpisodeStats again = RunEpisode(replay, task, mixed);
    EXPECT_TRUE(again.AllArrived() && !again.collision) << "task " << k;
    EXPECT_EQ(again.team_cost, a.team_cost) << "task " << k;
  }
  EXPECT_GT(solved, tasks / 2);
  EXPECT_LT(static_cast<double>(astar_states), max_state_ratio * uniform_states)
      << "A* " << astar_states << " states, uniform cost " << uniform_states;
}

TEST(BestResponse, AStarFindsTheSameCostInFewerStates) {
  for (const char* name : {"near-grid9", "aoba18"}) {
    SCOPED_TRACE(name);
    ShippedSetup f(name);
    // Measured: 14x (near-grid9) and 64x (aoba18) fewer states; 1/4 leaves a wide margin.
    ExpectAStarMatchesUniformCost(f, &f.search, 3, 30, 0.25);
  }
}

TEST(BestResponse, AStarAgainstAFrozenNetworkFindsTheSameCost) {
  ShippedSetup f("near-grid9");
  const auto frozen = FrozenNetwork(f.paths, 5);
  ExpectAStarMatchesUniformCost(f, frozen.get(), 4, 30, 1.0);
}

TEST(BestResponse, RemainingCostBoundIsEveryDronesShortestRest) {
  // 0 -(3)- 1 -(1)- 2: a drone one step into the 3-step edge toward 1, goal 2, has 2 + 1 left.
  auto g = MakeGraph(3, {{0, 1, 3}, {1, 2, 1}});
  auto paths = std::make_shared<const ShortestPaths>(g);
  WorldConfig wc;
  wc.max_steps = 30;
  World w(g, wc);
  Task task;
  task.starts = {0, 2};
  task.goals = {2, 0};
  w.Reset(task);
  EXPECT_EQ(RemainingCostBound(w, paths.get()), 4 + 4);
  EXPECT_EQ(RemainingCostBound(w, nullptr), 0);
  w.Step({1, 2});  // drone 0 starts along 0 -> 1; drone 1 waits
  EXPECT_EQ(RemainingCostBound(w, paths.get()), 3 + 4);
}

TEST(BestResponse, ReportsTheLimitAndRejectsBadArguments) {
  ShippedSetup f("aoba18");
  const Map& map = f.map;
  SearchPolicy& search = f.search;
  World w = f.NewWorld();
  w.Reset(GenerateTask(map.graph->NumNodes(), 3, 1, 0));
  std::vector<Policy*> others = {nullptr, &search, &search};
  const BestResponseResult r = SolveBestResponse(w, 0, others, 3);
  EXPECT_FALSE(r.solved);
  EXPECT_TRUE(r.limit_hit);
  EXPECT_EQ(r.expanded, 3);
  std::vector<Policy*> missing = {nullptr, nullptr, &search};
  EXPECT_THROW(SolveBestResponse(w, 0, missing, 10), std::invalid_argument);
  EXPECT_THROW(SolveBestResponse(w, 3, others, 10), std::invalid_argument);
}

}  // namespace
}  // namespace skylane
