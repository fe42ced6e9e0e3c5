// The bounded CBS's low level: focal space-time A* for one drone (cost <= w x its best under its
// constraints).
#pragma once

#include "common/core/types.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_plan.h"
#include "common/solver/conflict_table.h"
#include "common/solver/space_time_search.h"

namespace skylane::cbs {

// Like PlanAgent (states (node, t), wait or fly a whole edge, arriving at the goal ends the path,
// past the last constrained time a plain shortest path), but it expands, among the open states
// with f <= weight * (smallest open f), the one with the fewest conflicts with the other drones'
// plans. The path's arrival is at most weight times the drone's best arrival under its
// constraints; *lower_bound receives the smallest open f when the path was found (<= that best).
// weight 1 gives PlanAgent's cost.
bool PlanAgentFocal(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
                    const ConflictTable& cat, bool vanish, double weight, LowLevelStats* stats,
                    Plan* out, int* lower_bound);

}  // namespace skylane::cbs
