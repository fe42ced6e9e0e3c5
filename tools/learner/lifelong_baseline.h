// skylane-learner --mode lifelong: the search baseline flown in lifelong episodes (no network is
// trained in lifelong mode yet), its figures written where a training run writes its summary.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>

#include "common/core/world.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/search_policy.h"

namespace skylane {

struct LifelongBaselineOptions {
  int drones = 3;
  int episodes = 10;
  int horizon = 1000;
  double order_rate = 50.0;  // orders per 1,000 steps
  uint64_t seed = 1;  // episode k: the drones at GenerateTask(|V|, drones, seed, k)'s starts,
                      // the orders of the stream seeded MixSeed(seed, k)
  WorldConfig world;  // on_collision; vanish_at_goal and max_steps are set here
  SearchConfig search;
  // Polled at every step; once it returns true FlyLifelongBaseline throws LifelongStopped
  // (lifelong_stopped.h). Empty: never stops.
  std::function<bool()> stop_requested;
};

// Flies the search module (every drone) on `episodes` lifelong episodes; the same episodes
// `skylane-eval --mode lifelong --policy search` flies with the same map, drones, seed, horizon
// and rate. Returns the summary: deliveries, deliveries_per_1000_steps, mean/p95 service steps,
// mean wait steps, collisions, longest_stuck_steps, idle_fraction, steps, orders_released.
nlohmann::json FlyLifelongBaseline(std::shared_ptr<const ShortestPaths> paths,
                                   const LifelongBaselineOptions& options);

}  // namespace skylane
