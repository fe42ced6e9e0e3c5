// The decision-time rollout (RolloutPolicy) of a frozen DQN: among search drones (an exact
// simulation) it never costs more than the same network without it and never less than the best
// response; it keeps its shield's promises; its settings travel in the weights' metadata and bad
// ones are refused.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/features/encoder.h"
#include "common/learn/dqn.h"
#include "common/learn/dqn_metadata.h"
#include "common/learn/dqn_policy.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/policy/rollout_policy.h"
#include "common/policy/search_policy.h"
#include "common/solver/best_response.h"

namespace skylane {
namespace {

// near-grid9 with an untrained network (seed 3) and a weak pull toward the search module (skip
// 0.2), so it deviates from the search module and leaves a lot for a rollout to win.
struct NearGrid9 {
  Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  std::shared_ptr<const ShortestPaths> paths = std::make_shared<const ShortestPaths>(map.graph);
  std::shared_ptr<const SearchPolicy> search = std::make_shared<const SearchPolicy>(paths);
  std::shared_ptr<const Encoder> encoder =
      std::make_shared<const Encoder>(search, ActionMask::kNeighbors, true);
  WorldConfig wc{.max_steps = DefaultMaxSteps(*paths)};

  std::string Bytes(const PlanConfig& plan, int shield_lookahead = 0) const {
    const Mlp net(std::vector<int>{encoder->size(), 16, map.graph->NumNodes()}, 3);
    return SerializeNetwork(net, PolicyMetadataJson(*encoder, 0.2, encoder->layout().hint(), false,
                                                    shield_lookahead, plan));
  }
  // Drone 0 flies `learner`, drones 1 and 2 the search module.
  EpisodeStats Fly(Policy& learner, const Task& task) const {
    World w(map.graph, wc);
    SearchPolicy s1(*search), s2(*search);
    std::vector<Policy*> ps = {&learner, &s1, &s2};
    return RunEpisode(w, task, ps);
  }
};

// Team cost with the collision penalty the rollout uses by default (the comparison's unit).
double Cost(const EpisodeStats& s) {
  return s.team_cost + PlanConfig{}.collision_penalty * s.collisions;
}

void ExpectImprovesOnGreedy(int shield_lookahead, int depth) {
  NearGrid9 f;
  DqnPolicy greedy(f.Bytes({}, shield_lookahead), f.paths);
  DqnPolicy planned(f.Bytes({.depth = depth}, shield_lookahead), f.paths);
  ASSERT_EQ(planned.plan().depth, depth);
  int better = 0, arrived_greedy = 0, arrived_planned = 0;
  double sum_greedy = 0, sum_planned = 0;
  for (uint64_t k = 0; k < 80; ++k) {
    const Task task = GenerateTask(f.map.graph->NumNodes(), 3, 4, k);
    const EpisodeStats g = f.Fly(greedy, task), p = f.Fly(planned, task);
    // The rollout's own branch of the greedy action is the greedy episode, so its choice is never
    // worse (ties go to the greedy action).
    EXPECT_LE(Cost(p), Cost(g)) << "task " << k;
    better += Cost(p) < Cost(g);
    sum_greedy += Cost(g), sum_planned += Cost(p);
    arrived_greedy += g.AllArrived(), arrived_planned += p.AllArrived();
    if (p.AllArrived() && !p.collision) {
      // No policy of drone 0 beats its best response against the same search drones.
      World w(f.map.graph, f.wc);
      w.Reset(task);
      SearchPolicy s1(*f.search), s2(*f.search);
      std::vector<Policy*> others = {nullptr, &s1, &s2};
      const BestResponseResult br = SolveBestResponse(w, 0, others, 200000, f.paths.get());
      ASSERT_TRUE(br.solved) << "task " << k;
      EXPECT_GE(p.team_cost, br.team_cost) << "task " << k;
    }
  }
  EXPECT_GT(better, 20);  // the untrained network leaves plenty to win
  EXPECT_LT(sum_planned, 0.9 * sum_greedy);
  EXPECT_GE(arrived_planned, arrived_greedy);
}

TEST(DqnRollout, RolloutNeverCostsMoreThanGreedyNorLessThanTheBestResponse) {
  ExpectImprovesOnGreedy(0, 1);
}

TEST(DqnRollout, TwoDecisionsDeepToo) { ExpectImprovesOnGreedy(0, 2); }

TEST(DqnRollout, WithALookaheadShieldTheSimulationStaysExact) {
  // The candidates are the actions after the shield and the base action is the shielded greedy
  // one, so the drone flies what was simulated: the improvement still holds task by task.
  ExpectImprovesOnGreedy(6, 1);
}

TEST(DqnRollout, ATeamOfCopiesPlansOneDroneAtATime) {
  // Every drone flies the network and rolls out, the others simulated as the network: the drones
  // before it are planned first (their first-step choices known), so the team's simultaneous
  // deviations do not run into each other, and the team is cheaper than the greedy team.
  NearGrid9 f;
  const PlanConfig plan{.depth = 1, .others = PlanOthers::kCopies};
  DqnPolicy greedy(f.Bytes({}), f.paths);
  DqnPolicy planned(f.Bytes(plan), f.paths);
  World w(f.map.graph, f.wc);
  int collisions_greedy = 0, collisions_planned = 0, arrived_greedy = 0, arrived_planned = 0;
  double cost_greedy = 0, cost_planned = 0;
  for (uint64_t k = 0; k < 30; ++k) {
    const Task task = GenerateTask(f.map.graph->NumNodes(), 3, 8, k);
    std::vector<Policy*> g(3, &greedy), p(3, &planned);
    const EpisodeStats sg = RunEpisode(w, task, g), sp = RunEpisode(w, task, p);
    collisions_greedy += sg.collisions, collisions_planned += sp.collisions;
    arrived_greedy += sg.arrived, arrived_planned += sp.arrived;
    cost_greedy += Cost(sg), cost_planned += Cost(sp);
  }
  // The untrained team collides often and leaves most drones short of their goal.
  EXPECT_LE(collisions_planned * 3, collisions_greedy);
  std::printf("greedy: %d collisions, %d arrived, cost %.0f; planned: %d, %d, %.0f\n",
              collisions_greedy, arrived_greedy, cost_greedy, collisions_planned, arrived_planned,
              cost_planned);
  EXPECT_GT(arrived_planned, 2 * arrived_greedy);
  EXPECT_LT(cost_planned, 0.5 * cost_greedy);
}

TEST(DqnRollout, DepthZeroIsTheGreedyNetwork) {
  NearGrid9 f;
  DqnPolicy greedy(f.Bytes({}), f.paths);
  DqnPolicy off(f.Bytes({.depth = 2}), f.paths);
  off.set_plan({});  // skylane-eval --plan-depth 0
  for (uint64_t k = 0; k < 30; ++k) {
    const Task task = GenerateTask(f.map.graph->NumNodes(), 3, 6, k);
    EXPECT_EQ(f.Fly(greedy, task).team_cost, f.Fly(off, task).team_cost) << "task " << k;
  }
}

TEST(DqnRollout, SettingsTravelInTheMetadata) {
  NearGrid9 f;
  const PlanConfig plan{
      .depth = 3, .others = PlanOthers::kCopies, .collision_penalty = 40.0, .search_base = true};
  const DqnPolicy p(f.Bytes(plan), f.paths);
  EXPECT_EQ(p.plan().depth, 3);
  EXPECT_EQ(p.plan().others, PlanOthers::kCopies);
  EXPECT_EQ(p.plan().collision_penalty, 40.0);
  EXPECT_TRUE(p.plan().search_base);
  const DqnPolicy none(f.Bytes({}), f.paths);
  EXPECT_EQ(none.plan().depth, 0);
  EXPECT_EQ(ParsePlanOthers("search"), PlanOthers::kSearch);
  EXPECT_THROW(ParsePlanOthers("everyone"), std::invalid_argument);
}

TEST(DqnRollout, BadMetadataIsRefusedNamingTheField) {
  NearGrid9 f;
  const Mlp net(std::vector<int>{f.encoder->size(), 16, f.map.graph->NumNodes()}, 3);
  const auto with = [&](const std::string& key, const std::string& value) {
    std::string meta = PolicyMetadataJson(*f.encoder, 0.2, f.encoder->layout().hint());
    meta.insert(meta.size() - 1, ",\"" + key + "\":" + value);
    return SerializeNetwork(net, meta);
  };
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, std::string>>{{"plan_depth", "99"},
                                                        {"plan_depth", "-1"},
                                                        {"plan_others", "\"everyone\""},
                                                        {"plan_collision_penalty", "-5"},
                                                        {"plan_search_base", "1"}}) {
    try {
      DqnPolicy p(with(key, value), f.paths, "w.bin");
      ADD_FAILURE() << key << "=" << value << " was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("w.bin"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace skylane
