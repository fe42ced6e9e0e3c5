// The conflict avoidance table: where the other drones' current plans are, for tie-breaking.
#pragma once

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "common/core/types.h"
#include "common/solver/cbs_timeline.h"

namespace skylane::cbs {

// Where the other drones are, for tie-breaking among equally short paths (a "conflict avoidance
// table"): prefer the path that collides least with the current plans of the others.
class ConflictTable {
 public:
  ConflictTable(int num_nodes, const std::vector<Timeline>& others, bool vanish) : n_(num_nodes) {
    for (const Timeline& tl : others) {
      horizon_ = std::max(horizon_, tl.T());
      for (int t = 1; t <= tl.T(); ++t) {
        if (tl.at[t] != kNoNode) ++vertex_[Key(tl.at[t], t)];
      }
      for (int s = 0; s < tl.T(); ++s) {
        if (tl.fly_from[s] != kNoNode) ++flights_[FlightKey(tl.fly_from[s], tl.fly_to[s], s)];
      }
      if (!vanish && tl.T() >= 0) parked_.emplace_back(tl.goal, tl.T());
    }
  }
  int horizon() const { return horizon_; }
  bool empty() const { return vertex_.empty() && flights_.empty() && parked_.empty(); }
  // Conflicts of being AT v at time t.
  int At(NodeId v, int t) const {
    int c = 0;
    if (t <= horizon_) {
      auto it = vertex_.find(Key(v, t));
      if (it != vertex_.end()) c += it->second;
    }
    for (const auto& [g, T] : parked_) c += (g == v && t > T) ? 1 : 0;
    return c;
  }
  // Head-on conflicts of flying u->v during steps [t, t + k - 1].
  int Fly(NodeId u, NodeId v, int t, int k) const {
    if (flights_.empty()) return 0;
    int c = 0;
    for (int s = t; s < t + k && s < horizon_; ++s) {
      auto it = flights_.find(FlightKey(v, u, s));
      if (it != flights_.end()) c += it->second;
    }
    return c;
  }
  // Conflicts of parking at goal g from time t on (stay-at-goal): others passing g later.
  int ParkFrom(NodeId g, int t) const {
    int c = 0;
    for (int s = t + 1; s <= horizon_; ++s) {
      auto it = vertex_.find(Key(g, s));
      if (it != vertex_.end()) c += it->second;
    }
    return c;
  }

 private:
  int64_t Key(NodeId v, int t) const { return static_cast<int64_t>(t) * n_ + v; }
  int64_t FlightKey(NodeId u, NodeId v, int s) const {
    return (static_cast<int64_t>(s) * n_ + u) * n_ + v;
  }
  int n_;
  int horizon_ = 0;
  std::unordered_map<int64_t, int> vertex_;
  std::unordered_map<int64_t, int> flights_;
  std::vector<std::pair<NodeId, int>> parked_;
};

}  // namespace skylane::cbs
