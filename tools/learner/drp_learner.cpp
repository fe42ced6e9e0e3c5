#include "drp_learner.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/core/task.h"
#include "common/drp/drp_map.h"
#include "common/drp/drp_rules.h"
#include "common/drp/world_factory.h"
#include "common/features/drp_encoder.h"
#include "common/learn/dqn_weights.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/search_policy.h"
#include "common/train/drp_dqn_policy.h"
#include "common/train/local_environment.h"
#include "common/train/trainer.h"
#include "progress_log.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace skylane::learner {
namespace {

// What a team did on the held-back tasks, in the challenge's terms.
struct DrpEval {
  int episodes = 0;
  double cost = 0;      // sum over episodes of the drones' arrival steps (limit: never)
  int all_arrived = 0;  // episodes in which every drone reached its goal
  int collisions = 0;   // episodes with a collision
  json ToJson() const {
    return {{"episodes", episodes},
            {"mean_cost", episodes ? cost / episodes : 0.0},
            {"all_arrived_rate", episodes ? double(all_arrived) / episodes : 0.0},
            {"collision_rate", episodes ? double(collisions) / episodes : 0.0}};
  }
};

// Flies `tasks` in `world` (a DRP world) with one policy per drone (a drone at its goal is
// pinned there).
DrpEval Fly(World& world, const std::vector<Task>& tasks, const std::vector<Policy*>& policies) {
  DrpEval e;
  std::vector<NodeId> actions;
  for (const Task& t : tasks) {
    world.Reset(t);
    actions.assign(world.NumDrones(), kNoNode);
    while (!world.done()) {
      for (int i = 0; i < world.NumDrones(); ++i) {
        const DroneState& d = world.drones()[i];
        actions[i] = d.Active() ? policies[i]->Act(Observe(world, i)) : d.goal;
      }
      world.Step(actions);
    }
    const DrpEpisode& ep = *DrpEpisodeOf(world);
    bool all = true;
    for (const DrpDrone& d : ep.drones()) {
      e.cost += d.arrival_step > 0 ? d.arrival_step : ep.config().time_limit;
      all = all && d.arrival_step > 0;
    }
    e.all_arrived += all ? 1 : 0;
    e.collisions += ep.collisions() > 0 ? 1 : 0;
    ++e.episodes;
  }
  return e;
}

std::string ResolveDrpMapDir(const std::string& map) {
  if (fs::is_directory(map)) return map;
  const fs::path shipped = fs::path(SKYLANE_MAPS_DIR) / "drp" / map;
  if (fs::is_directory(shipped)) return shipped.string();
  throw std::invalid_argument("--rules drp: --map '" + map +
                              "' is neither a map_NAME/ folder nor a folder of " +
                              (fs::path(SKYLANE_MAPS_DIR) / "drp").string());
}

void RefuseUnderDrp(const LearnerOptions& o) {
  const TrainerConfig& tc = o.trainer;
  auto refuse = [](const std::string& what) {
    throw std::invalid_argument("--rules drp: " + what + " does not apply under DRP rules");
  };
  if (!o.local) refuse("training against a server (use --local)");
  if (o.resume) refuse("--resume");
  if (o.record_every > 0) refuse("--record-every");
  if (o.lifelong) refuse("--mode lifelong");
  if (tc.teacher_episodes > 0) refuse("--teacher (the best response plans skylane worlds)");
  if (tc.difference_reward) refuse("--difference-reward");
  if (tc.shield || tc.shield_lookahead > 0 || o.shield_lookahead_auto) {
    refuse("a shield (it restarts a world from DroneState)");
  }
  if (tc.plan_depth > 0) refuse("--plan-depth (the rollout restarts a world from DroneState)");
  if (tc.distil != DistilSource::kNone) refuse("--distil");
  for (const std::string& m : o.methods) {
    if (m != "marl-sa" && m != "search") refuse("--method " + m + " (marl-sa and search are)");
  }
}

}  // namespace

int RunDrpLearner(const LearnerOptions& o) {
  RefuseUnderDrp(o);
  const std::string dir = ResolveDrpMapDir(o.map);
  const DrpConfig drp;  // the challenge's: speed 5, terminated, 100 steps
  const Map map = LoadDrpMap(dir, "", drp.speed);
  auto paths = std::make_shared<const ShortestPaths>(map.graph);
  TrainerConfig tc = o.trainer;
  tc.world.rules = RuleSetKind::kDrp;
  tc.world.max_steps = o.max_steps > 0 ? o.max_steps : drp.time_limit;
  tc.search.vanish_at_goal = false;  // DRP drones stay pinned at their goal
  fs::create_directories(o.out_dir);
  const fs::path out(o.out_dir);

  const uint64_t eval_seed = o.eval_seed != 0 ? o.eval_seed : MixSeed(tc.seed, 0x6576616c);
  std::vector<Task> eval_tasks;
  for (int k = 0; k < o.eval_episodes; ++k) {
    eval_tasks.push_back(GenerateTask(map.graph->NumNodes(), tc.drones, eval_seed, k));
  }
  WorldConfig eval_config = tc.world;
  World eval_world = MakeWorld(map.graph, eval_config, drp);
  SearchPolicy search(paths, tc.search);
  const std::vector<Policy*> search_team(tc.drones, &search);
  const DrpEval search_eval = Fly(eval_world, eval_tasks, search_team);

  json summary{{"map", map.name},
               {"rules", "drp"},
               {"map_nodes", map.graph->NumNodes()},
               {"drones", tc.drones},
               {"seed", tc.seed},
               {"eval_seed", eval_seed},
               {"search_rule", ToString(tc.search.rule)},
               {"eval_episodes", o.eval_episodes},
               {"encoder", "drp-tau-v1"}};
  summary["methods"]["search"] = search_eval.ToJson();
  spdlog::info("drp: {} ({} nodes), {} drones; search module on {} held-back tasks: cost {:.2f}",
               map.name, map.graph->NumNodes(), tc.drones, search_eval.episodes,
               search_eval.episodes ? search_eval.cost / search_eval.episodes : 0.0);
  for (const std::string& mname : o.methods) {
    if (mname == "search") continue;
    TrainerConfig cfg = tc;
    cfg.method = ParseTrainMethod(mname);
    LocalEnvironment env(paths, cfg.world, cfg.search);
    cfg.encoder = std::make_shared<DrpEncoder>(std::make_shared<SearchPolicy>(paths, cfg.search),
                                               cfg.mask, cfg.search_hint,
                                               cfg.drone_blocks ? cfg.drones - 1 : 0, &env.world());
    Trainer trainer(paths, cfg, &env);
    std::ofstream csv(out / (mname + ".csv"), std::ios::trunc);
    csv << EpisodeCsvHeader() << '\n';
    ProgressLog progress(mname, cfg.rounds, 0, trainer.total_episodes());
    auto on_episode = [&](const EpisodeRecord& r) {
      csv << EpisodeCsvRow(r) << '\n';
      progress.Add(r);
    };
    trainer.Run(on_episode, {}, 0);
    csv.close();
    const std::string bytes = trainer.WeightBytes(0);
    WriteFileAtomically((out / (mname + ".weights")).string(), bytes);
    for (size_t k = 0; k < trainer.round_weights().size(); ++k) {
      WriteFileAtomically((out / (mname + ".round" + std::to_string(k + 1) + ".weights")).string(),
                          trainer.round_weights()[k]);
    }
    // The deployed team (every drone flies the network, greedy), and drone 0 among search drones.
    std::vector<std::unique_ptr<DqnPolicy>> copies;
    std::vector<Policy*> team, mixed;
    for (int i = 0; i < cfg.drones; ++i) {
      copies.push_back(MakeDrpDqnPolicy(bytes, paths, &eval_world, "trained network"));
      team.push_back(copies.back().get());
      mixed.push_back(i == 0 ? copies.back().get() : static_cast<Policy*>(&search));
    }
    const DrpEval deployed = Fly(eval_world, eval_tasks, team);
    const DrpEval among = Fly(eval_world, eval_tasks, mixed);
    json entry = deployed.ToJson();
    entry["among_search"] = among.ToJson();
    entry["train_seconds"] = progress.elapsed_s();
    entry["train_episodes"] = trainer.total_episodes();
    entry["rounds"] = cfg.rounds;
    entry["episodes_per_round"] = cfg.episodes_per_round;
    entry["updates"] = trainer.learner(0).updates();
    summary["methods"][mname] = entry;
    spdlog::info(
        "{}: greedy team on {} held-back DRP tasks: cost {:.2f} (search {:.2f}), all arrived "
        "{:.4f}, collisions {:.4f}; drone 0 among search drones: cost {:.2f} ({:.0f} s training)",
        mname, deployed.episodes, deployed.episodes ? deployed.cost / deployed.episodes : 0.0,
        search_eval.episodes ? search_eval.cost / search_eval.episodes : 0.0,
        deployed.episodes ? double(deployed.all_arrived) / deployed.episodes : 0.0,
        deployed.episodes ? double(deployed.collisions) / deployed.episodes : 0.0,
        among.episodes ? among.cost / among.episodes : 0.0, progress.elapsed_s());
  }
  WriteFileAtomically((out / "summary.json").string(), summary.dump(2) + "\n");
  std::cout << summary.dump() << std::endl;
  return 0;
}

}  // namespace skylane::learner
