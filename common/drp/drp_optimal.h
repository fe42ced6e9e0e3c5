// The optimal solver under DRP rules: conflict-based search with the distance-5 collision rule.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/types.h"
#include "common/drp/drp_planner.h"
#include "common/drp/drp_space_time.h"
#include "common/drp/drp_subset_bound.h"

namespace skylane {

struct DrpOptimalOptions {
  int time_limit = DrpConfig{}.time_limit;  // the episode's step limit
  // > 0: give up (with a proven lower bound) after this much CPU time of the calling thread
  double time_budget_seconds = 10;
  int64_t max_nodes = 2'000'000;  // and after this many constraint-tree nodes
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

struct DrpProofOptions {
  int time_limit = DrpConfig{}.time_limit;  // the episode's step limit
  double cpu_seconds = 10;  // the whole proof's budget: CPU time of the calling thread
  // Problems of at most group_drones drones (at most DrpGroupSearch::kMaxDrones): the joint
  // search over all of them first, stopped after group_labels labels (or the budget).
  int group_drones = 4;
  int64_t group_labels = 6'000'000;
  // The subsets' bound (pairs, triples, then quadruples while the budget lasts).
  DrpSubsetBoundOptions subsets = {.max_group = 4, .max_labels = 1'000'000, .max_quadruples = 80};
  int64_t cbs_nodes = 2'000'000;  // then conflict-based search with the rest of the budget
};

struct DrpProof {
  bool proven = false;  // plan is optimal; lower_bound is its cost
  int lower_bound = 0;  // a proven lower bound on the optimum
  DrpPlan plan;         // the best plan known: the incumbent, or a cheaper one the search found
  std::string method;   // what gave the bound: "group", "subsets", "cbs" or "" (none better)
};

// Proves the incumbent plan (e.g. the planner's) optimal or bounds the optimum from below, with
// every method of this file in turn until the incumbent's cost is reached or the budget is spent:
// at most group_drones drones, the exact joint search (DrpGroupSearch, told the incumbent's cost:
// it finds a cheaper plan or proves there is none); then the subsets' bound
// (ComputeDrpSubsetBound); then conflict-based search (SolveDrpOptimal). The bound is the largest
// of theirs.
DrpProof ProveDrpPlan(const DrpPlaces& places, const std::vector<NodeId>& starts,
                      const std::vector<NodeId>& goals, const DrpPlan& incumbent,
                      const DrpProofOptions& options = {});

}  // namespace skylane
