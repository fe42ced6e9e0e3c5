// Where a planned drone is at every time step (for conflict detection), and its timed path.
#pragma once

#include "common/core/types.h"
#include "common/paths/path_checker.h"
#include "common/solver/cbs_plan.h"

namespace skylane::cbs {

// Where each drone is at every time: AT a node or flying (from, to, start of the flight).
struct Timeline {
  std::vector<NodeId> at;  // size T+1; kNoNode while on an edge
  std::vector<NodeId> fly_from, fly_to;
  std::vector<int> fly_start;  // per step s (s -> s+1), size T; fly_from = kNoNode when waiting
  NodeId goal = kNoNode;
  int T() const { return static_cast<int>(at.size()) - 1; }
};

Timeline MakeTimeline(const Plan& p, NodeId start, NodeId goal);
// The plan as the path checker's timed path (states[t] for t = 0..arrival).
TimedPath ToTimedPath(const Plan& p, NodeId start);

}  // namespace skylane::cbs
