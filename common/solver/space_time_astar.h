// The optimal solver's low level: space-time A* for one drone under its CBS constraints.
#pragma once

#include "common/core/types.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_plan.h"
#include "common/solver/conflict_table.h"
#include "common/solver/space_time_search.h"

namespace skylane::cbs {

// Space-time A* for one drone: states (node, t), actions wait or fly a whole edge; arriving at
// the goal ends the path. Optimal for the constraints (consistent heuristic d(., goal); every
// path into (node, t) costs t); among optimal paths it takes one with the fewest conflicts with
// the other drones' plans (lexicographic (f, conflicts) order). Once t passes the last
// constrained time and the others' plans the rest is a plain shortest path, so the search space
// is finite and "no path" is detected.
bool PlanAgent(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
               const ConflictTable& cat, bool vanish, LowLevelStats* stats, Plan* out);

}  // namespace skylane::cbs
