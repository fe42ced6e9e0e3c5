// A bounded-suboptimal conflict-based search: focal search on the constraint tree (ECBS style).
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/optimal_solver.h"

namespace skylane {

struct FocalOptions {
  bool vanish_at_goal = true;             // as WorldConfig::vanish_at_goal
  double weight = 1.02;                   // suboptimality bound w >= 1: cost <= w * optimum
  int64_t max_high_nodes = 1000000;       // constraint-tree nodes expanded before giving up
  int64_t max_low_expansions = 50000000;  // space-time A* expansions over the whole solve
  double time_limit_ms = 0.0;             // CPU-time limit of the solving thread; 0 = none
  // An incumbent from the fleet planner (SippPlanner with this CPU budget; 0 = none): returned as
  // soon as the search's proven bound shows that it costs at most weight x the optimum.
  double incumbent_ms = 20.0;
  // When the search ends at a limit with no incumbent (none asked for, or the planner found none
  // within incumbent_ms), the fleet planner gets this CPU budget for a plan to fly (0 = none).
  double fallback_ms = 1000.0;
  int horizon = 100000;  // the planner's latest arrival (the episode's step limit)
  // The pairwise dependency heuristic on the node bounds (as SolverOptions).
  bool pairwise_heuristic = true;
  int64_t pair_max_nodes = 64;
  int64_t heuristic_share = 100;  // (the search is time-limited; its own expansions are few)
};

struct FocalResult {
  // kSolved: the plan is proven within the weight (cost <= weight * lower_bound). kLimit: not
  // proven within the limit; `paths` still holds the best collision-free plan found (the fleet
  // planner's incumbent) when there is one, and has_plan() says so.
  SolveStatus status = SolveStatus::kLimit;
  std::vector<TimedPath> paths;  // one per drone when there is a plan (empty otherwise)
  int cost = 0;                  // team cost of the plan (sum of arrival times)
  // Proven lower bound on the optimum: the smallest node bound in the open list when the plan
  // was found (cost <= weight * lower_bound); on a limit, the best bound reached so far.
  int lower_bound = 0;
  int64_t high_expanded = 0;
  int64_t high_generated = 0;
  int64_t low_expansions = 0;
  int incumbent_cost = 0;  // the planner's plan cost (0 when it found none), proven or not
  // "focal" (the search's own plan), "incumbent" (the planner's) or "none" (no plan)
  std::string method = "focal";
  double ms = 0.0;      // wall clock
  double cpu_ms = 0.0;  // CPU time of the solving thread
  std::string message;  // why it stopped, when not solved
  bool solved() const { return status == SolveStatus::kSolved; }
  // A collision-free plan to fly: always when solved, and on a limit when an incumbent exists.
  bool has_plan() const { return !paths.empty(); }
  // What is proven about the plan: cost / optimum <= cost / lower_bound (0 without a plan).
  double ProvenSuboptimality() const {
    return has_plan() ? static_cast<double>(cost) / std::max(1, lower_bound) : 0.0;
  }
};

// ECBS-style bounded CBS on the world's rules (the optimal solver's constraints,
// docs/SEARCH.md). Low level: focal space-time A* (PlanAgentFocal: a path within weight x the
// drone's best under its constraints, with the fewest conflicts; it also returns that best's lower
// bound). High level: a node's bound is the sum of its drones' low-level bounds (no plan in its
// subtree costs less); among the open nodes with cost <= weight * (smallest open bound) it expands
// the one with the fewest conflicts. So the plan costs at most weight times the optimum, and the
// smallest open bound is a proven lower bound. weight 1 gives optimal plans (without the exact
// solver's joint A* hand-over). With an incumbent (a collision-free plan of the fleet planner),
// the search stops as soon as incumbent cost <= weight * bound and returns the cheaper of the two.
// When the bound is not proven within the limits, the incumbent is still returned (status
// kLimit, has_plan()), with its proven suboptimality cost / lower_bound.
class FocalCbs {
 public:
  explicit FocalCbs(std::shared_ptr<const ShortestPaths> paths, FocalOptions options = {});
  // Thread-safe. Throws std::invalid_argument on an invalid task.
  FocalResult Solve(const Task& task) const;
  const FocalOptions& options() const { return options_; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  FocalOptions options_;
};

}  // namespace skylane
