#include "bench.h"

#include <chrono>
#include <ctime>
#include <stdexcept>
#include <vector>

#include "common/core/cpu_clock.h"
#include "common/core/rng.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/drp/drp_episode.h"
#include "common/drp/drp_map.h"
#include "common/drp/drp_rules.h"
#include "common/drp/world_factory.h"

namespace skylane::drp {
namespace {

// A random available action of every drone, without building the action list.
void RandomActions(const DrpEpisode& episode, Rng& rng, NodeId* actions) {
  const Graph& g = episode.graph();
  const auto& drones = episode.drones();
  for (size_t i = 0; i < drones.size(); ++i) {
    const DrpDrone& d = drones[i];
    if (d.reached) {
      actions[i] = d.goal;
    } else if (d.at == kNoNode) {
      actions[i] = d.target;
    } else {
      const auto& nbs = g.Neighbors(d.at);
      const uint64_t k = rng.Uniform(nbs.size() + 1);
      actions[i] = k == 0 ? d.at : nbs[k - 1].node;
    }
  }
}

}  // namespace

BenchResult RunBench(const BenchOptions& options) {
  const Map map = LoadDrpMapNamed(options.maps_dir, options.map);
  const int nv = map.graph->NumNodes();
  if (options.drones < 1 || options.drones > nv) {
    throw std::invalid_argument("--drones must be 1.." + std::to_string(nv) + " on " + options.map);
  }
  WorldConfig config;
  config.rules = RuleSetKind::kDrp;
  const DrpConfig drp;
  config.max_steps = drp.time_limit;
  World world = MakeWorld(map.graph, config, drp);
  DrpEpisode episode(map.graph, drp);
  Rng rng(options.seed);
  std::vector<NodeId> actions(options.drones);
  BenchResult r;
  uint64_t task = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = ProcessCpuSeconds();
  if (options.through_world) {
    for (int64_t s = 0; s < options.steps; ++s) {
      if (world.done()) {
        world.Reset(GenerateTask(nv, options.drones, options.seed, task++));
        ++r.episodes;
      }
      RandomActions(*DrpEpisodeOf(world), rng, actions.data());
      world.Step(actions);
    }
  } else {
    for (int64_t s = 0; s < options.steps; ++s) {
      if (episode.done()) {
        const Task t = GenerateTask(nv, options.drones, options.seed, task++);
        episode.Reset(t.starts, t.goals);
        ++r.episodes;
      }
      RandomActions(episode, rng, actions.data());
      episode.Step(actions.data());
    }
  }
  r.cpu_seconds = ProcessCpuSeconds() - c0;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.steps = options.steps;
  r.steps_per_second = r.cpu_seconds > 0 ? r.steps / r.cpu_seconds : 0;
  return r;
}

}  // namespace skylane::drp
