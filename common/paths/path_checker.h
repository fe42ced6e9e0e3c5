// An independent validator of timed paths against the world's rules (docs/WORLD.md).
#pragma once

#include <string>
#include <vector>

#include "common/core/graph.h"
#include "common/core/task.h"
#include "common/core/world.h"

namespace skylane {

// states[t] is where the drone is at time t (t = 0 is the start). A path ends when the drone
// arrives at its goal (then it vanishes, or parks there forever when vanish_at_goal is false),
// or at the end of the recording (crash, truncation).
struct TimedPath {
  std::vector<Position> states;
  bool crashed = false;  // recorded paths only: the drone crashed at its last state and left
};

struct Conflict {
  EventType type = EventType::kVertexCollision;  // kVertexCollision or kEdgeCollision
  DroneId a = kNoDrone;
  DroneId b = kNoDrone;
  int time = 0;            // end of the step (vertex) or the step t-1 -> t (edge)
  NodeId node = kNoNode;   // vertex node, or the edge's end a flew from
  NodeId node2 = kNoNode;  // edge: the end a flew to
};

struct CheckOptions {
  bool vanish_at_goal = true;
  bool require_arrival = true;  // every path must end AT its goal
};

struct CheckResult {
  bool ok = true;                   // no error and no conflict
  std::vector<std::string> errors;  // malformed paths (bad moves, wrong start, ...)
  std::vector<Conflict> conflicts;  // collisions between well-formed paths
  std::string Summary() const;
};

CheckResult CheckPaths(const Graph& graph, const Task& task, const std::vector<TimedPath>& paths,
                       const CheckOptions& options = {});

// Team cost of a set of paths: sum over drones of (path length in steps).
int PathsCost(const std::vector<TimedPath>& paths);

// Records the paths a World produces, for checking: call Start after Reset and Record after
// each Step.
class PathRecorder {
 public:
  void Start(const World& world);
  void Record(const World& world);
  const std::vector<TimedPath>& paths() const { return paths_; }

 private:
  std::vector<TimedPath> paths_;
  std::vector<char> open_;
};

}  // namespace skylane
