// The state of one episode that every rule set keeps: the task, the drones, the step, the end.
#pragma once

#include <vector>

#include "common/core/drone_state.h"
#include "common/core/task.h"

namespace skylane {

struct EpisodeState {
  Task task;
  std::vector<DroneState> drones;
  int step = 0;
  bool done = true;
  bool terminated = false;
  bool truncated = false;
  int total_collisions = 0;
};

}  // namespace skylane
