#include "lifelong_baseline.h"

#include <string>
#include <vector>

#include "common/core/rng.h"
#include "common/core/task.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/policy/policy.h"
#include "lifelong_stopped.h"
#include "lifelong_tally.h"

namespace skylane {

nlohmann::json FlyLifelongBaseline(std::shared_ptr<const ShortestPaths> paths,
                                   const LifelongBaselineOptions& options) {
  WorldConfig wc = options.world;
  wc.vanish_at_goal = false;  // lifelong drones stay in the world
  wc.max_steps = options.horizon;
  SearchConfig sc = options.search;
  sc.vanish_at_goal = false;
  SearchPolicy search(paths, sc);
  const int nodes = paths->graph().NumNodes();
  LifelongTally tally;
  std::vector<NodeId> actions(options.drones);
  for (int k = 0; k < options.episodes; ++k) {
    LifelongConfig lc;
    lc.stream.rate_per_1000_steps = options.order_rate;
    lc.stream.seed = MixSeed(options.seed, static_cast<uint64_t>(k));
    World world = MakeLifelongWorld(paths, wc, lc);
    world.Reset(GenerateTask(nodes, options.drones, options.seed, k));
    while (!world.done()) {
      if (options.stop_requested && options.stop_requested()) {
        throw LifelongStopped{"episode " + std::to_string(k + 1) + "/" +
                              std::to_string(options.episodes) + ", step " +
                              std::to_string(world.step())};
      }
      for (DroneId i = 0; i < options.drones; ++i) actions[i] = search.Act(Observe(world, i));
      world.Step(actions);
    }
    tally.Add(world);
  }
  nlohmann::json j{{"mode", "lifelong"},
                   {"episodes", options.episodes},
                   {"horizon", options.horizon},
                   {"order_rate_per_1000_steps", options.order_rate},
                   {"search_rule", ToString(sc.rule)}};
  j.update(tally.Json());
  return j;
}

}  // namespace skylane
