// MARL-SA under DRP rules (skylane-learner --rules drp's pieces): a short fixed-seed run on
// map_3x3 trains a network whose greedy team flies the challenge's cost well below the same
// network untrained; the environment's team reward is minus the challenge's cost; DRP weights
// record their encoder and rules, and each side refuses the other's.
#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/drp/drp_map.h"
#include "common/drp/drp_rules.h"
#include "common/drp/world_factory.h"
#include "common/features/drp_encoder.h"
#include "common/learn/dqn.h"
#include "common/learn/dqn_policy.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/search_policy.h"
#include "common/train/drp_dqn_policy.h"
#include "common/train/local_environment.h"
#include "common/train/trainer.h"

namespace skylane {
namespace {

struct Drp3x3 {
  Map map = LoadDrpMapNamed(std::string(SKYLANE_SOURCE_DIR) + "/maps/drp", "map_3x3");
  std::shared_ptr<const ShortestPaths> paths = std::make_shared<ShortestPaths>(map.graph);
};

TrainerConfig DrpConfigFor(int drones, int episodes, double skip) {
  TrainerConfig c;
  c.method = TrainMethod::kMarlSa;
  c.drones = drones;
  c.rounds = 1;
  c.episodes_per_round = episodes;
  c.seed = 7;
  c.dqn = DqnConfig::Default(9);
  c.dqn.input_skip = skip;
  c.eps_start_first = 1.0;
  c.world.rules = RuleSetKind::kDrp;
  c.world.max_steps = 100;
  c.search.vanish_at_goal = false;
  return c;
}

// Mean challenge cost (sum of arrival steps, 100 for none) of a team of copies on `tasks`.
double TeamCost(const Drp3x3& m, const std::string& bytes, const std::vector<Task>& tasks,
                int* collisions) {
  World world = MakeWorld(m.map.graph, WorldConfig{.rules = RuleSetKind::kDrp});
  std::vector<std::unique_ptr<DqnPolicy>> team;
  double cost = 0;
  *collisions = 0;
  std::vector<NodeId> actions;
  for (const Task& t : tasks) {
    world.Reset(t);
    team.clear();
    for (int i = 0; i < world.NumDrones(); ++i) {
      team.push_back(MakeDrpDqnPolicy(bytes, m.paths, &world, "test"));
    }
    actions.assign(world.NumDrones(), kNoNode);
    while (!world.done()) {
      for (int i = 0; i < world.NumDrones(); ++i) {
        const DroneState& d = world.drones()[i];
        actions[i] = d.Active() ? team[i]->Act(Observe(world, i)) : d.goal;
      }
      world.Step(actions);
    }
    const DrpEpisode& ep = *DrpEpisodeOf(world);
    for (const DrpDrone& d : ep.drones()) cost += d.arrival_step > 0 ? d.arrival_step : 100;
    *collisions += ep.collisions() > 0 ? 1 : 0;
  }
  return cost / static_cast<double>(tasks.size());
}

// The weight bytes of a run of `episodes` training episodes (0: the untrained network).
std::string Train(const Drp3x3& m, TrainerConfig c, int episodes) {
  LocalEnvironment env(m.paths, c.world, c.search);
  c.encoder = std::make_shared<DrpEncoder>(std::make_shared<SearchPolicy>(m.paths, c.search),
                                           c.mask, c.search_hint, 0, &env.world());
  Trainer trainer(m.paths, c, &env);
  if (episodes > 0) EXPECT_TRUE(trainer.Run({}, {}, 0));
  return trainer.WeightBytes(0);
}

TEST(DrpLearnerTest, TrainedGreedyTeamFliesCheaperThanUntrained) {
  const Drp3x3 m;
  // From zero (no skip toward the search module), so what the team does it learned.
  constexpr int kEpisodes = 4000;
  const TrainerConfig c = DrpConfigFor(2, kEpisodes, 0.0);
  const std::string untrained = Train(m, c, 0);
  const std::string trained = Train(m, c, kEpisodes);
  std::vector<Task> tasks;
  for (int k = 0; k < 200; ++k) tasks.push_back(GenerateTask(9, 2, 991, k));
  int untrained_collisions = 0, trained_collisions = 0;
  const double before = TeamCost(m, untrained, tasks, &untrained_collisions);
  const double after = TeamCost(m, trained, tasks, &trained_collisions);
  std::cout << "map_3x3, 2 drones, " << kEpisodes << " episodes: mean challenge cost " << after
            << " (untrained " << before << "), collisions " << trained_collisions << " ("
            << untrained_collisions << ") of " << tasks.size() << "\n";
  EXPECT_LT(after, 0.7 * before);  // measured: 98.0 against 169.3 (0.58), 2 against 16 collisions
  EXPECT_LE(trained_collisions, untrained_collisions);
}

TEST(DrpLearnerTest, TeamRewardIsMinusTheChallengeCost) {
  const Drp3x3 m;
  const TrainerConfig c = DrpConfigFor(3, 1, 0.0);
  LocalEnvironment env(m.paths, c.world, c.search);  // every drone on the search module
  for (int k = 0; k < 50; ++k) {
    env.Reset(GenerateTask(9, 3, 5, k), {false, false, false});
    double sum = 0;
    while (!env.done()) sum += env.Step({kNoNode, kNoNode, kNoNode}).team_reward;
    double cost = 0;
    for (const DrpDrone& d : DrpEpisodeOf(env.world())->drones()) {
      cost += d.arrival_step > 0 ? d.arrival_step : 100;
    }
    EXPECT_EQ(sum, -cost) << "task " << k;
  }
}

TEST(DrpLearnerTest, WeightsRecordTheirRulesAndEachSideRefusesTheOther) {
  const Drp3x3 m;
  const std::string drp = Train(m, DrpConfigFor(2, 1, 3.0), 0);
  std::string meta;
  DeserializeNetwork(drp, &meta, "drp");
  EXPECT_NE(meta.find("\"encoder\":\"drp-tau-v1\""), std::string::npos) << meta;
  EXPECT_NE(meta.find("\"rules\":\"drp\""), std::string::npos) << meta;
  // Skylane's frozen policy refuses them, naming DRP.
  try {
    DqnPolicy p(drp, m.paths, "drp.weights");
    ADD_FAILURE() << "skylane's DqnPolicy took DRP weights";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("trained under DRP rules"), std::string::npos) << e.what();
  }
  // A network trained under skylane's rules on a map of the same size is refused by DRP.
  TrainerConfig sc = DrpConfigFor(2, 1, 3.0);
  sc.world = WorldConfig{};
  sc.search = SearchConfig{};
  LocalEnvironment senv(m.paths, sc.world, sc.search);
  Trainer strainer(m.paths, sc, &senv);
  const std::string skylane = strainer.WeightBytes(0);
  World world = MakeWorld(m.map.graph, WorldConfig{.rules = RuleSetKind::kDrp});
  try {
    MakeDrpDqnPolicy(skylane, m.paths, &world, "skylane.weights");
    ADD_FAILURE() << "a DRP team took skylane weights";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("trained under skylane rules"), std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(MakeDrpDqnPolicy(drp, m.paths, &world, "drp.weights"));
}

}  // namespace
}  // namespace skylane
