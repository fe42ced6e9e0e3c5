#include "common/paths/remaining_cost.h"

namespace skylane {

int RemainingCostBound(const World& world, const ShortestPaths* paths) {
  if (paths == nullptr) return 0;
  int sum = 0;
  for (const DroneState& d : world.drones()) {
    if (!d.Active()) continue;
    const int rest = d.pos.OnEdge() ? d.pos.edge_steps - d.pos.progress : 0;
    const NodeId from = d.pos.OnEdge() ? d.pos.next : d.pos.node;
    const int dist = paths->Distance(from, d.goal);
    if (dist >= kUnreachable) return kUnreachable;  // this drone can never arrive
    sum += rest + dist;
  }
  return sum;
}

}  // namespace skylane
