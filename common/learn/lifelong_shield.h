// The lookahead shield of lifelong learned drones: a move is flown only when a copy of the real
// lifelong world, stepped with it and then with every drone on the fleet rule, has no collision.
#pragma once

#include <memory>
#include <vector>

#include "common/core/world.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/fleet_step.h"
#include "common/policy/search_policy.h"

namespace skylane {

// ShieldSimulation (common/learn) looks ahead in a one-shot world rebuilt from the drones, where a
// drone that reaches its pick-up parks there and an idle drone never gets an order; in lifelong
// mode that is not the world that will be flown, and learned teams collided through it (3 of 3
// evaluation episodes on aoba43 with 20 drones). This one copies the world itself (its rules,
// orders and assignment), so the look-ahead is the future the fleet rule would fly.
class LifelongShield {
 public:
  // `search`: the other drones' rule (vanish_at_goal must be false); `horizon` > 0 steps.
  LifelongShield(std::shared_ptr<const ShortestPaths> paths, const SearchConfig& search,
                 int horizon);

  // Every drone's action under the rule in `world` now (what each rule-following drone flies).
  void RuleActions(const World& world, std::vector<NodeId>* out);
  // Whether `world` stepped once with `first` (kNoNode: that drone's `rule` action) and then
  // with every drone on the rule has no collision within horizon() steps (or before it ends).
  bool Safe(const World& world, const std::vector<NodeId>& first, const std::vector<NodeId>& rule);
  int horizon() const { return horizon_; }
  // The longest edge of the map in steps + 2: a drone that starts along any edge is seen to its
  // end and one step on.
  static int DefaultHorizon(const Graph& graph);

 private:
  int horizon_;
  SearchPolicy search_;
  FleetStep fleet_;
  bool use_fleet_;
  World sim_;
  std::vector<NodeId> joint_;
};

}  // namespace skylane
