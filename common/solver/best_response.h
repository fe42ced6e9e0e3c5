// The best one drone can do while the others keep their policies: uniform-cost search over world
// states in which only that drone's action is free (a bound on what a learner among them can
// reach).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/core/world.h"
#include "common/paths/remaining_cost.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"

namespace skylane {

struct BestResponseResult {
  bool solved = false;          // a joint run where every drone arrives without a collision
  bool limit_hit = false;       // stopped at max_expanded before an answer
  int team_cost = 0;            // the least team cost over the free drone's choices
  std::vector<NodeId> actions;  // the free drone's action at each step 0, 1, ... of that run
  int64_t expanded = 0;         // world states expanded
};

// `world` has just been Reset. `policies[i]` acts for drone i != free; they must be
// deterministic functions of the observation (the search module is; so is a frozen greedy DQN).
// The free drone, when AT a node, may wait or start along any edge; collisions and the step
// limit end a branch. Dijkstra on the team cost (each step costs the number of active drones),
// with states deduplicated on every drone's position and status, so the result is exact within
// `max_expanded` states.
// With `paths` (the world's map), the search is A*: every active drone still needs at least the
// steps of its shortest path from where it is (the rest of its edge, then d(next, goal)), and each
// step lowers that by at most one while it costs one per active drone, so the bound is consistent
// and the answer's cost is the same as without it, found in fewer states (docs/LEARNING.md).
BestResponseResult SolveBestResponse(const World& world, DroneId free,
                                     std::span<Policy* const> policies, int64_t max_expanded,
                                     const ShortestPaths* paths = nullptr);

// The A* bound above is RemainingCostBound (common/paths/remaining_cost.h).

// Replays a fixed action sequence: actions[obs.step] (waits once it runs out).
class ActionSequencePolicy : public Policy {
 public:
  explicit ActionSequencePolicy(std::vector<NodeId> actions = {}) : actions_(std::move(actions)) {}
  void Set(std::vector<NodeId> actions) { actions_ = std::move(actions); }
  NodeId Act(const Observation& obs) override {
    const size_t t = static_cast<size_t>(obs.step);
    return t < actions_.size() ? actions_[t] : obs.me().pos.node;
  }
  std::string name() const override { return "action-sequence"; }

 private:
  std::vector<NodeId> actions_;
};

}  // namespace skylane
