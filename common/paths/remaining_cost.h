// The least steps a world's active drones still need: each one's rest of its edge plus its
// shortest distance from there to its goal, summed (a lower bound on the team's remaining cost).
#pragma once

#include "common/core/world.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

// 0 without paths; kUnreachable when an active drone can never arrive.
int RemainingCostBound(const World& world, const ShortestPaths* paths);

}  // namespace skylane
