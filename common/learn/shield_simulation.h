// The lookahead shield's safety check: the world stepped a few steps ahead with every drone on the
// search module after one given joint step, looking for a collision.
#pragma once

#include <vector>

#include "common/core/world.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane {

// The longest lookahead a weights file may ask its shield for (steps).
constexpr int kMaxShieldLookahead = 1000;

class ShieldSimulation {
 public:
  // `search`: the map, the world's vanish-at-goal rule and the module the drones fly after the
  // first step (copied); `horizon`: the steps looked ahead (H > 0).
  ShieldSimulation(const SearchPolicy& search, int horizon);

  // Whether the world, stepped from this observation with the joint action `first` (kNoNode:
  // that drone's search module choice) and then with every drone on the search module, has no
  // collision within horizon() steps. False for an observation too late in an episode to look
  // ahead from.
  bool Safe(const Observation& obs, const std::vector<NodeId>& first);
  int horizon() const { return horizon_; }

 private:
  int horizon_;
  World world_;
  SearchPolicy search_;
};

}  // namespace skylane
