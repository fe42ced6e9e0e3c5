// The optimal solver's low level: space-time A* for one drone under its CBS constraints.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "common/core/types.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_plan.h"
#include "common/solver/conflict_table.h"

namespace skylane::cbs {

struct LowLevelStats {
  int64_t expansions = 0;
  int64_t calls = 0;
  int64_t budget = 0;
};

// Space-time A* for one drone: states (node, t), actions wait or fly a whole edge; arriving at
// the goal ends the path. Optimal for the constraints (consistent heuristic d(., goal); every
// path into (node, t) costs t); among optimal paths it takes one with the fewest conflicts with
// the other drones' plans (lexicographic (f, conflicts) order). Once t passes the last
// constrained time and the others' plans the rest is a plain shortest path, so the search space
// is finite and "no path" is detected.
bool PlanAgent(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
               const ConflictTable& cat, bool vanish, LowLevelStats* stats, Plan* out);

// The plan through `states` (node, time), listed from the last state back to the start as the
// parent links give them, finished from the last state along a shortest path to `goal`.
void BuildPlan(const ShortestPaths& sp, NodeId goal, std::vector<std::pair<NodeId, int>> states,
               Plan* out);

}  // namespace skylane::cbs
