// Optimal multi-drone planner on the world's rules: conflict-based search (CBS) with a space-time
// A* low level that knows multi-step edges and range constraints for head-on conflicts
// (docs/SEARCH.md).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

struct SolverOptions {
  bool vanish_at_goal = true;             // as WorldConfig::vanish_at_goal
  int64_t max_high_nodes = 500000;        // CBS nodes expanded before giving up (~1 KB each)
  int64_t max_low_expansions = 50000000;  // space-time A* expansions over the whole solve
  // CPU time of the solving thread (ThreadCpuMs), not wall clock, so results do not depend on
  // the machine's load; 0 = none.
  double time_limit_ms = 0.0;
  // With at most joint_max_drones drones, CBS hands over to an optimal joint-state A* after
  // cbs_nodes_before_joint expanded nodes (corridor and siding symmetries where CBS explodes).
  int joint_max_drones = 4;
  int64_t cbs_nodes_before_joint = 200;
  int64_t max_joint_states = 3000000;  // about 60 bytes each
  // The pairwise dependency heuristic (cached two-drone sub-solves of at most pair_max_nodes
  // nodes each) on the constraint tree: an admissible h, so plans stay optimal.
  bool pairwise_heuristic = true;
  int64_t pair_max_nodes = 64;
  int64_t heuristic_share = 4;  // its sub-solves' expansions <= this x the search's + 200,000
};

enum class SolveStatus : uint8_t {
  kSolved,      // paths are conflict-free and of minimum sum of costs
  kLimit,       // no solution within the limit (nodes, expansions or CPU time)
  kInfeasible,  // proved impossible (a drone cannot reach its goal at all)
};
const char* ToString(SolveStatus s);

struct SolveResult {
  SolveStatus status = SolveStatus::kLimit;
  std::vector<TimedPath> paths;  // one per drone when solved; states[t] for t = 0..arrival
  int cost = 0;                  // sum over drones of the arrival times (the team cost)
  int64_t high_expanded = 0;     // CBS nodes expanded
  int64_t high_generated = 0;    // CBS nodes generated
  int64_t low_expansions = 0;    // space-time A* states expanded, summed over all calls
  int64_t low_calls = 0;
  int64_t joint_expanded = 0;  // joint A* states expanded (when it ran)
  std::string method = "cbs";  // "cbs" or "joint-astar": the search that gave the answer
  double ms = 0.0;             // wall-clock time of the solve
  double cpu_ms = 0.0;         // CPU time of the solving thread (robust on a busy machine)
  std::string message;         // why it stopped, when not solved
  bool solved() const { return status == SolveStatus::kSolved; }
};

class OptimalSolver {
 public:
  explicit OptimalSolver(std::shared_ptr<const ShortestPaths> paths, SolverOptions options = {});
  // Thread-safe: one solver may serve several threads.
  SolveResult Solve(const Task& task) const;
  const SolverOptions& options() const { return options_; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  SolverOptions options_;
};

}  // namespace skylane
