// Planning under DRP rules: exact flight tables, shortest flights, and a prioritized planner.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/core/graph.h"
#include "common/core/types.h"
#include "common/drp/drp_episode.h"

namespace skylane {

struct DrpPoint {
  double x = 0.0;
  double y = 0.0;
};

// Every directed edge's flight as the DRP rules fly it from the node's point: the drone's point
// after each step, the last one on the far node (an arrival, or a 5-unit move that rounding put
// exactly on it). Flights are the same from every visit, since a drone leaves a node from its
// exact point. Also the steps of the fastest flight between every two nodes (no other drone).
class DrpFlights {
 public:
  DrpFlights(std::shared_ptr<const Graph> graph, double speed);

  const Graph& graph() const { return *graph_; }
  double speed() const { return speed_; }
  // The points after steps 1..k of the flight u -> v (u, v adjacent).
  const std::vector<DrpPoint>& Flight(NodeId u, NodeId v) const;
  int FlightSteps(NodeId u, NodeId v) const { return static_cast<int>(Flight(u, v).size()); }
  // Fewest steps from u to v alone (shortest path over FlightSteps); -1 when unreachable.
  int Steps(NodeId u, NodeId v) const { return steps_[u * graph_->NumNodes() + v]; }
  DrpPoint Point(NodeId v) const { return {graph_->node(v).x, graph_->node(v).y}; }

 private:
  std::shared_ptr<const Graph> graph_;
  double speed_;
  std::vector<std::vector<std::vector<DrpPoint>>> flights_;  // [u][index in Neighbors(u)]
  std::vector<int> steps_;
};

// A joint plan: actions[t][i] is drone i's action at step t + 1 (a node id, as the DRP
// environment takes it); arrival[i] the step drone i first stands on its goal (0: never).
struct DrpPlan {
  // Every drone reaches its goal. When false but actions is not empty, the plan is still free of
  // collisions and the drones with arrival 0 never arrive; empty actions: no plan was found.
  bool complete = false;
  std::vector<std::vector<NodeId>> actions;
  std::vector<int> arrival;
  int cost = 0;            // sum of arrival steps, time_limit for a drone that never arrives
  int orders_tried = 0;    // priority orders tried
  int lns_iterations = 0;  // rounds of large-neighbourhood search run
};

struct DrpPlannerOptions {
  int time_limit = DrpConfig{}.time_limit;  // the episode's step limit
  int max_orders = 400;       // priority orders to try (the first: longest flight first)
  int lns_iterations = 3000;  // then: rounds of freeing and replanning a few drones of the best
  int lns_max_group = 8;      // at most this many drones freed per round (at least 2)
  // > 0: a round that costs d more is still taken with probability exp(-d / T), T falling
  // linearly from this to 0 over the rounds (simulated annealing); the best plan seen is kept.
  double lns_temperature = 0;
  double time_budget_seconds = 0;  // > 0: stop both phases after this much wall-clock time
  uint64_t seed = 1;               // for the shuffled orders after the first and the free drones
};

// Prioritized planning with DRP distance conflicts: drones, in a priority order, each take the
// earliest-arriving flight plan (space-time A* over (place, step), a place being a node or a
// point of a flight, so drones wait at nodes and in the middle of edges) whose point after every
// step keeps the collision distance from every drone planned before it, and whose goal stays
// clear until the time limit (drones stay pinned at their goal). A drone that cannot arrive
// gets the collision-free plan ending nearest its goal. Tries up to max_orders priority orders
// (the longest flight first, then each delayed drone moved to the front, then moves and
// shuffles around the best) and keeps the cheapest, then improves it by large-neighbourhood
// search (a few drones freed and replanned against the rest, kept when no worse); stops at the
// lower bound. Exact under the DRP rules because the flights are the rules' own points.
DrpPlan PlanPrioritized(const DrpFlights& flights, const std::vector<NodeId>& starts,
                        const std::vector<NodeId>& goals, const DrpPlannerOptions& options = {});
class DrpPlaces;  // common/drp/drp_space_time.h
// The same on places already built from the flights (they are reused across problems).
DrpPlan PlanPrioritized(const DrpPlaces& places, const std::vector<NodeId>& starts,
                        const std::vector<NodeId>& goals, const DrpPlannerOptions& options = {});

// Sum over drones of the fewest steps to the goal (collisions ignored): a lower bound.
int DrpLowerBound(const DrpFlights& flights, const std::vector<NodeId>& starts,
                  const std::vector<NodeId>& goals);

}  // namespace skylane
