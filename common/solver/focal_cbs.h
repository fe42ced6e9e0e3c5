// A bounded-suboptimal conflict-based search: focal search on the constraint tree (ECBS style).
#pragma once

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
  double time_limit_ms = 0.0;             // wall-clock limit; 0 = none
};

struct FocalResult {
  SolveStatus status = SolveStatus::kLimit;
  std::vector<TimedPath> paths;  // one per drone when solved
  int cost = 0;                  // team cost of the plan (sum of arrival times)
  // Proven lower bound on the optimum: the smallest cost in the open list when the plan was
  // found (cost <= weight * lower_bound); on a limit, the best bound reached so far.
  int lower_bound = 0;
  int64_t high_expanded = 0;
  int64_t high_generated = 0;
  int64_t low_expansions = 0;
  double ms = 0.0;      // wall clock
  double cpu_ms = 0.0;  // CPU time of the solving thread
  std::string message;  // why it stopped, when not solved
  bool solved() const { return status == SolveStatus::kSolved; }
};

// CBS on the world's rules (the optimal solver's constraints and optimal low level, docs/SEARCH.md)
// whose high level expands, among the open nodes with cost <= weight * (smallest open cost), the
// one with the fewest conflicts (then the lower cost). Every node's cost is a lower bound of its
// subtree, so the returned plan costs at most weight times the optimum. weight 1 expands like the
// exact solver's CBS (without its joint A* hand-over).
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
