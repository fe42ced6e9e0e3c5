// A drone in an episode: where it is (a node, or part-way along an edge), its status and cost.
#pragma once

#include <cstdint>

#include "common/core/types.h"

namespace skylane {

enum class DroneStatus : uint8_t { kActive, kArrived, kCrashed };
const char* ToString(DroneStatus s);

// Where a drone is: AT `node` (next == kNoNode), or ON the edge node->next having flown
// `progress` of its `edge_steps` steps (1 <= progress < edge_steps).
struct Position {
  NodeId node = kNoNode;
  NodeId next = kNoNode;
  int progress = 0;
  int edge_steps = 0;
  bool OnEdge() const { return next != kNoNode; }
  bool operator==(const Position&) const = default;
};

struct DroneState {
  Position pos;
  DroneStatus status = DroneStatus::kActive;
  NodeId start = kNoNode;
  NodeId goal = kNoNode;
  int cost = 0;  // steps this drone has been active so far
  bool Active() const { return status == DroneStatus::kActive; }
};

}  // namespace skylane
