// LifelongTally: a lifelong world's end-of-episode figures summed over episodes, and their JSON
// (shared by the lifelong search baseline and the lifelong learner's evaluation rows).
#pragma once

#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "common/core/stats.h"
#include "common/core/world.h"
#include "common/lifelong/lifelong_rules.h"

namespace skylane {

struct LifelongTally {
  int64_t steps = 0, released = 0, delivered = 0, collisions = 0, drone_steps = 0, idle = 0;
  int longest_stuck = 0;
  std::vector<double> service, wait;

  // Adds a finished episode of a lifelong world.
  void Add(const World& world) {
    const LifelongStats& s = LifelongOf(world)->stats();
    steps += world.step();
    released += s.released;
    delivered += s.delivered;
    collisions += s.collisions;
    drone_steps += s.drone_steps;
    idle += s.idle_drone_steps;
    longest_stuck = std::max(longest_stuck, s.longest_stuck);
    service.insert(service.end(), s.service_steps.begin(), s.service_steps.end());
    wait.insert(wait.end(), s.wait_steps.begin(), s.wait_steps.end());
  }

  // steps, orders_released, deliveries, deliveries_per_1000_steps, mean/p95 service steps, mean
  // wait steps, collisions, longest_stuck_steps, idle_fraction.
  nlohmann::json Json() const {
    const auto mean = [](const std::vector<double>& v) {
      double sum = 0;
      for (double x : v) sum += x;
      return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
    };
    return {{"steps", steps},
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
};

}  // namespace skylane
