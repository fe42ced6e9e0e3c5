// Optimal joint-state A* over every drone at once: the solver's fallback where CBS explodes.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "common/core/task.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"

namespace skylane::cbs {

struct JointOutcome {
  bool solved = false;
  bool limit = false;
  int cost = 0;
  std::vector<TimedPath> paths;
  int64_t expanded = 0;
};

// Joint-state A* (no time dimension: the world's rules do not depend on time) with the sum of
// the drones' remaining shortest-path distances as an admissible, consistent heuristic. Used
// when CBS runs out of its node budget (corridor and siding symmetries that make CBS explode).
JointOutcome JointAStar(const ShortestPaths& sp, const Task& task, bool vanish, int64_t max_states,
                        const std::function<bool()>& out_of_time);

}  // namespace skylane::cbs
