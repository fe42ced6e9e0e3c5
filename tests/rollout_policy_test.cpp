// The rollout wrapper around policies that are not networks: drone 0 rolling out the search module
// (the paper's rule, the improved rule) or the fleet rule among search drones (an exact
// simulation) never costs more than its base policy and costs less on some tasks.
#include "common/policy/rollout_policy.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/policy/search_policy.h"

namespace skylane {
namespace {

// Team cost with the collision penalty the rollout uses by default (the comparison's unit).
double Cost(const EpisodeStats& s) {
  return s.team_cost + PlanConfig{}.collision_penalty * s.collisions;
}

struct Counts {
  int tasks = 0, better = 0;
  double base = 0, rolled = 0;
};

// Drone 0 flies `base_rule` (then the rollout around it), the other drones `others_rule` (the
// simulation's search module, so the simulation is exact), on `tasks` fixed seeds; every task is
// checked to cost no more with the rollout.
Counts Compare(const std::string& map_name, SearchRule base_rule, SearchRule others_rule,
               int drones, int tasks, int depth) {
  const Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/" + map_name);
  const auto paths = std::make_shared<const ShortestPaths>(map.graph);
  const SearchPolicy search(paths, SearchConfig{.rule = others_rule});
  const WorldConfig wc{.max_steps = DefaultMaxSteps(*paths)};
  SearchPolicy base(paths, SearchConfig{.rule = base_rule});
  RolloutPolicy rollout(base, search, PlanConfig{.depth = depth});
  EXPECT_EQ(rollout.name(), "rollout-" + base.name());
  Counts c;
  for (uint64_t k = 0; k < static_cast<uint64_t>(tasks); ++k) {
    const Task task = GenerateTask(map.graph->NumNodes(), drones, 4, k);
    std::vector<SearchPolicy> others(drones, search);
    std::vector<Policy*> flown(drones), rolled(drones);
    for (int i = 0; i < drones; ++i) flown[i] = rolled[i] = &others[i];
    flown[0] = &base;
    rolled[0] = &rollout;
    World w(map.graph, wc);
    const EpisodeStats b = RunEpisode(w, task, flown);
    const int64_t simulated = rollout.simulated_steps();
    const EpisodeStats r = RunEpisode(w, task, rolled);
    EXPECT_GT(rollout.simulated_steps(), simulated) << "task " << k;
    // The base's own branch is the base's episode (ties go to the base action), so the rollout's
    // choice is never worse.
    EXPECT_LE(Cost(r), Cost(b)) << map_name << " task " << k;
    ++c.tasks;
    c.better += Cost(r) < Cost(b);
    c.base += Cost(b);
    c.rolled += Cost(r);
  }
  std::printf("%s, %s among %s: %d of %d tasks cheaper, cost %.0f -> %.0f\n", map_name.c_str(),
              ToString(base_rule), ToString(others_rule), c.better, c.tasks, c.base, c.rolled);
  return c;
}

TEST(RolloutPolicy, ThePapersRuleRolledOutNeverCostsMoreAndBreaksItsDeadlocks) {
  // The paper's rule read literally deadlocks; drone 0's rollout finds the way out where its base
  // stays stuck.
  const Counts c = Compare("near-grid9.json", SearchRule::kPaper, SearchRule::kPaper, 3, 30, 1);
  EXPECT_GE(c.better, 5);
  EXPECT_LT(c.rolled, 0.5 * c.base);
}

TEST(RolloutPolicy, TheImprovedRuleRolledOutNeverCostsMore) {
  const Counts c =
      Compare("near-grid9.json", SearchRule::kImproved, SearchRule::kImproved, 4, 30, 1);
  EXPECT_GE(c.better, 5);
}

TEST(RolloutPolicy, TheFleetRuleAmongImprovedDronesRolledOutTwoDecisionsDeepNeverCostsMore) {
  // The base (the fleet rule) is not what the others fly (the improved rule): the rollout must
  // fly its own base after each tried action for its choice to beat that base.
  const Counts c = Compare("near-grid9.json", SearchRule::kFleet, SearchRule::kImproved, 4, 30, 2);
  EXPECT_GE(c.better, 2);
}

TEST(RolloutPolicy, ARolloutOfARolloutFliesItsBaseInTheSimulation) {
  // The base is itself a rollout of the improved rule, which the simulated others do not fly: the
  // outer rollout beats it only by flying it after each tried action (flying the search module
  // instead would reproduce the inner rollout's choices exactly).
  const Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  const auto paths = std::make_shared<const ShortestPaths>(map.graph);
  const SearchPolicy search(paths);
  const WorldConfig wc{.max_steps = DefaultMaxSteps(*paths)};
  SearchPolicy inner_base(search);
  RolloutPolicy inner(inner_base, search, PlanConfig{.depth = 1});
  RolloutPolicy outer(inner, search, PlanConfig{.depth = 1});
  EXPECT_EQ(outer.name(), "rollout-rollout-" + search.name());
  int better = 0;
  for (uint64_t k = 0; k < 40; ++k) {
    const Task task = GenerateTask(map.graph->NumNodes(), 4, 4, k);
    std::vector<SearchPolicy> others(4, search);
    std::vector<Policy*> flown = {&inner, &others[1], &others[2], &others[3]};
    std::vector<Policy*> rolled = {&outer, &others[1], &others[2], &others[3]};
    World w(map.graph, wc);
    const EpisodeStats b = RunEpisode(w, task, flown);
    const EpisodeStats r = RunEpisode(w, task, rolled);
    EXPECT_LE(Cost(r), Cost(b)) << "task " << k;
    better += Cost(r) < Cost(b);
  }
  std::printf("rollout of a rollout: %d of 40 tasks cheaper\n", better);
  EXPECT_GE(better, 1);
}

TEST(RolloutPolicy, DepthZeroAndDronesThatDoNotDecideGetTheBaseAction) {
  const Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  const auto paths = std::make_shared<const ShortestPaths>(map.graph);
  const SearchPolicy search(paths, SearchConfig{.rule = SearchRule::kPaper});
  SearchPolicy base(search);
  RolloutPolicy off(base, search, PlanConfig{});
  RolloutPolicy on(base, search, PlanConfig{.depth = 1});
  const WorldConfig wc{.max_steps = DefaultMaxSteps(*paths)};
  World w(map.graph, wc);
  w.Reset(GenerateTask(map.graph->NumNodes(), 3, 4, 1));
  std::vector<NodeId> joint(3);
  int on_edge = 0;
  for (int t = 0; t < 30 && !w.done(); ++t) {
    for (DroneId i = 0; i < 3; ++i) {
      const Observation obs = Observe(w, i);
      EXPECT_EQ(off.Act(obs), base.Act(obs));
      if (!obs.me().Active() || obs.me().pos.OnEdge()) {
        on_edge += obs.me().pos.OnEdge();
        EXPECT_EQ(on.Act(obs), base.Act(obs));
      }
      joint[i] = base.Act(obs);
    }
    w.Step(joint);
  }
  EXPECT_GT(on_edge, 0);
  EXPECT_EQ(off.simulated_steps(), 0);
  EXPECT_EQ(on.simulated_steps(), 0);
}

}  // namespace
}  // namespace skylane
