// A CBS constraint (vertex, or a range of flight start times) and one drone's set of them.
#pragma once

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "common/core/types.h"

namespace skylane::cbs {

// A CBS constraint on one drone: not AT `u` at time t1 (vertex), or not starting the flight
// u->v at any time in [t1, t2] (range; a one-step vertex swap is the range [t, t]).
struct Constraint {
  bool vertex = true;
  DroneId agent = kNoDrone;
  NodeId u = kNoNode;
  NodeId v = kNoNode;
  int t1 = 0;
  int t2 = 0;
};

struct AgentConstraints {
  int num_nodes = 0;
  std::unordered_set<int64_t> vertex;                                    // t * |V| + node
  std::unordered_map<int64_t, std::vector<std::pair<int, int>>> ranges;  // u * |V| + v
  int last_time = -1;       // no constraint mentions a later time (vertex t, range start t2)
  int last_goal_time = -1;  // latest vertex constraint on the goal (stay-at-goal arrivals)

  void Add(const Constraint& c, NodeId goal) {
    if (c.vertex) {
      vertex.insert(static_cast<int64_t>(c.t1) * num_nodes + c.u);
      last_time = std::max(last_time, c.t1);
      if (c.u == goal) last_goal_time = std::max(last_goal_time, c.t1);
    } else {
      ranges[static_cast<int64_t>(c.u) * num_nodes + c.v].emplace_back(c.t1, c.t2);
      last_time = std::max(last_time, c.t2);
    }
  }
  bool VertexBlocked(NodeId n, int t) const {
    return !vertex.empty() && vertex.count(static_cast<int64_t>(t) * num_nodes + n) > 0;
  }
  bool StartBlocked(NodeId u, NodeId v, int t) const {
    if (ranges.empty()) return false;
    auto it = ranges.find(static_cast<int64_t>(u) * num_nodes + v);
    if (it == ranges.end()) return false;
    for (const auto& [a, b] : it->second) {
      if (t >= a && t <= b) return true;
    }
    return false;
  }
};

}  // namespace skylane::cbs
