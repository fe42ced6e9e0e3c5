// What one step of a world did: rewards, events (arrivals, collisions, invalid actions), the end.
#pragma once

#include <cstdint>
#include <vector>

#include "common/core/types.h"

namespace skylane {

enum class EventType : uint8_t {
  kArrived,          // drone reached its goal (node)
  kVertexCollision,  // drone and other ended the step AT the same node (node)
  kEdgeCollision,    // drone flew node->node2 while other flew node2->node this step
  kInvalidAction,    // out-of-range node id (the drone waited); node = the raw action
};
const char* ToString(EventType t);

struct Event {
  EventType type = EventType::kArrived;
  DroneId drone = kNoDrone;
  DroneId other = kNoDrone;
  NodeId node = kNoNode;
  NodeId node2 = kNoNode;
  bool operator==(const Event&) const = default;
};

struct StepResult {
  int step = 0;                 // number of steps taken so far (1 after the first Step)
  double team_reward = 0.0;     // -(active drones) + arrivals - collisions
  std::vector<double> rewards;  // per drone: -1 if active, +1 on arrival, -1 per collision
  std::vector<Event> events;    // in a deterministic order
  int collisions = 0;           // collision pairs this step
  bool terminated = false;      // all drones arrived, or a collision ended the episode
  bool truncated = false;       // max_steps reached without termination
};

}  // namespace skylane
