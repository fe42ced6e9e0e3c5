// The optimal solver under DRP rules: conflict-based search with the distance-5 collision rule.
#pragma once

#include <cstdint>
#include <vector>

#include "common/core/types.h"
#include "common/drp/drp_planner.h"
#include "common/drp/drp_space_time.h"

namespace skylane {

struct DrpOptimalOptions {
  int time_limit = DrpConfig{}.time_limit;  // the episode's step limit
  double time_budget_seconds = 10;  // > 0: give up (with a proven lower bound) after this long
  int64_t max_nodes = 2'000'000;    // and after this many constraint-tree nodes
  // A known collision-free cost (e.g. the planner's): the search stops as soon as its lower bound
  // reaches it, which proves that cost optimal. 0: none.
  int incumbent = 0;
  // Conflicts (the first of each colliding pair) whose children are tried before branching; the
  // one raising the cost most is branched on. 1: always the earliest conflict.
  int branch_candidates = 4;
};

struct DrpOptimalResult {
  // The optimum is proven: `lower_bound` is the optimal cost. Then `plan` holds an optimal plan
  // when the search found it itself (plan.actions not empty), or is empty when the search stopped
  // because its bound reached the incumbent, which is then optimal.
  bool proven = false;
  int lower_bound = 0;  // a proven lower bound on the optimal cost (the optimum when proven)
  DrpPlan plan;         // the optimal plan found by the search (empty otherwise)
  int64_t nodes = 0;    // constraint-tree nodes expanded
  double seconds = 0;
};

// Best-first conflict-based search over the sum of arrival steps (the time limit for a drone that
// never arrives — the challenge's cost). A conflict is two drones at places closer than the
// collision distance after the same step; its two branches forbid either drone its place at that
// step (a parked drone forbidden its goal must arrive later). The low level is PlanDrone with the
// drone's constraints as hard and the other drones' tracks as soft collisions, so the first
// conflict-free node is optimal, and the cheapest open node bounds the optimum from below.
DrpOptimalResult SolveDrpOptimal(const DrpPlaces& places, const std::vector<NodeId>& starts,
                                 const std::vector<NodeId>& goals,
                                 const DrpOptimalOptions& options = {});

// A lower bound on the optimal cost from pairs: every pair of drones is solved alone (as above,
// `pair_options` each; a pair's proven lower bound is used when it is not finished), and the
// bound is the best sum over disjoint pairs (and single drones at their fewest steps) — valid
// because removing drones never makes the others' cost higher. Often tighter than the full
// search's bound when a few pairs block each other badly.
int DrpPairwiseBound(const DrpPlaces& places, const std::vector<NodeId>& starts,
                     const std::vector<NodeId>& goals, const DrpOptimalOptions& pair_options);

}  // namespace skylane
