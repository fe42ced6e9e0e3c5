// Brute-force optimal team cost by Dijkstra over joint drone states (tiny instances, for tests).
#pragma once

#include <cstdint>

#include "common/core/graph.h"
#include "common/core/task.h"

namespace skylane {

struct JointSearchResult {
  bool solved = false;  // false: no collision-free joint plan, or max_states reached
  bool limit = false;   // max_states reached
  int cost = 0;         // minimum team cost (sum over drones of active steps)
  int64_t states = 0;   // joint states expanded
};

// Independent of the CBS solver: it enumerates every joint action of the drones at nodes (wait
// or any neighbour) and applies the world's collision rules directly (docs/WORLD.md).
JointSearchResult JointOptimalCost(const Graph& graph, const Task& task, bool vanish_at_goal,
                                   int64_t max_states = 2000000);

}  // namespace skylane
