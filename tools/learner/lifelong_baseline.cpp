#include "lifelong_baseline.h"

#include <algorithm>
#include <vector>

#include "common/core/rng.h"
#include "common/core/stats.h"
#include "common/core/task.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/policy/policy.h"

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
  std::vector<double> service, wait;
  int64_t steps = 0, delivered = 0, released = 0, collisions = 0, drone_steps = 0, idle = 0;
  int longest_stuck = 0;
  std::vector<NodeId> actions(options.drones);
  for (int k = 0; k < options.episodes; ++k) {
    LifelongConfig lc;
    lc.stream.rate_per_1000_steps = options.order_rate;
    lc.stream.seed = MixSeed(options.seed, static_cast<uint64_t>(k));
    World world = MakeLifelongWorld(paths, wc, lc);
    world.Reset(GenerateTask(nodes, options.drones, options.seed, k));
    while (!world.done()) {
      for (DroneId i = 0; i < options.drones; ++i) actions[i] = search.Act(Observe(world, i));
      world.Step(actions);
    }
    const LifelongStats& s = LifelongOf(world)->stats();
    steps += world.step();
    delivered += s.delivered;
    released += s.released;
    collisions += s.collisions;
    drone_steps += s.drone_steps;
    idle += s.idle_drone_steps;
    longest_stuck = std::max(longest_stuck, s.longest_stuck);
    service.insert(service.end(), s.service_steps.begin(), s.service_steps.end());
    wait.insert(wait.end(), s.wait_steps.begin(), s.wait_steps.end());
  }
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
  };
  return {{"mode", "lifelong"},
          {"episodes", options.episodes},
          {"horizon", options.horizon},
          {"order_rate_per_1000_steps", options.order_rate},
          {"search_rule", ToString(sc.rule)},
          {"steps", steps},
          {"orders_released", released},
          {"deliveries", delivered},
          {"deliveries_per_1000_steps", steps > 0 ? 1000.0 * delivered / steps : 0.0},
          {"mean_service_steps", mean(service)},
          {"p95_service_steps", Percentile(service, 0.95)},
          {"mean_wait_steps", mean(wait)},
          {"collisions", collisions},
          {"longest_stuck_steps", longest_stuck},
          {"idle_fraction", drone_steps > 0 ? static_cast<double>(idle) / drone_steps : 0.0}};
}

}  // namespace skylane
