// The settings of one room (its world, episodes and step timeout), as the server and the wire see
// them.
#pragma once

#include <cstdint>
#include <string>

#include "common/core/world.h"

namespace skylane {

struct RoomSpec {
  std::string name = "default";
  std::string map = "near-grid9";
  int num_drones = 3;
  uint64_t seed = 1;
  bool vanish_at_goal = true;
  CollisionMode on_collision = CollisionMode::kEndEpisode;
  int max_steps = 0;             // 0 = DefaultMaxSteps of the map
  uint32_t step_timeout_ms = 0;  // 0 = the server's step_timeout_ms
  uint64_t max_episodes = 0;     // 0 = unlimited
};

}  // namespace skylane
