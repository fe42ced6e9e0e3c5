// The one high-level loop of conflict-based search, shared by the exact and the focal CBS.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_heuristic.h"
#include "common/solver/cbs_plan.h"
#include "common/solver/conflict_table.h"
#include "common/solver/optimal_solver.h"
#include "common/solver/space_time_search.h"

namespace skylane::cbs {

// A node of the constraint tree.
struct TreeNode {
  int parent = -1;
  Constraint constraint;  // the constraint added by this node (none at the root)
  Plan plan;              // the replanned path of constraint.agent
  int plan_bound = 0;     // no path of that drone under its constraints arrives earlier
  int cost = 0;           // sum of the arrivals of the node's plans
  int bound = 0;          // no plan below this node costs less (set by the ordering)
  int conflicts = 0;      // conflicting (pair, time) entries of the node's plans
  int depth = 0;
};
using ConstraintTree = std::deque<TreeNode>;  // a deque: plans stay put while children are added

// What tells one CBS from another: its low level, its node bounds and which node it expands
// next. The loop calls, in order: PlanDrone for the root plans, BoundRoot and Push(0); then, while
// !empty(): Stop (true ends the search, `stopped`), the node and time limits, Pop, and per child
// PlanDrone, BoundChild and Push; Expanded after a node's children.
class CbsOrdering {
 public:
  virtual ~CbsOrdering() = default;
  // One drone's path under `c`, tie-broken against the others' plans (`cat`); *lower_bound: no
  // path under c arrives earlier. False when there is none or low->budget ran out.
  virtual bool PlanDrone(const ShortestPaths& sp, NodeId start, NodeId goal,
                         const AgentConstraints& c, const ConflictTable& cat, bool vanish,
                         LowLevelStats* low, Plan* out, int* lower_bound) = 0;
  // Sets node.bound from each drone's lower bound (`bounds`, drone order) and the pairwise
  // heuristic's value (nullptr when it was not evaluated: no conflict, or no heuristic).
  virtual void BoundRoot(TreeNode& root, const std::vector<int>& bounds,
                         const PairwiseHeuristic::Value* h) = 0;
  virtual void BoundChild(const TreeNode& parent, TreeNode& child, const std::vector<int>& bounds,
                          const PairwiseHeuristic::Value* h) = 0;
  virtual void Push(const ConstraintTree& tree, int id) = 0;
  virtual bool empty() const = 0;
  virtual bool Stop(const ConstraintTree& tree, int64_t expanded) = 0;
  virtual int Pop(const ConstraintTree& tree, int64_t expanded) = 0;
  virtual void Expanded(const ConstraintTree& /*tree*/) {}
};

struct CbsLimits {
  bool vanish_at_goal = true;
  int64_t max_high_nodes = 0;      // nodes expanded before giving up
  int64_t max_low_expansions = 0;  // low-level expansions over the whole search
  double time_limit_ms = 0.0;      // 0 = none; measured by spent_ms
  // The time limit's clock (needed when time_limit_ms > 0): both solvers pass the CPU time their
  // thread has spent (ThreadCpuMs), never wall clock.
  std::function<double()> spent_ms;
  // The pairwise dependency heuristic: evaluated on every node with a conflict (its value goes
  // to BoundRoot / BoundChild, an infeasible pair prunes the node) and used to pick the conflict
  // to split (the earliest of the most dependent pair).
  bool pairwise_heuristic = true;
  int64_t pair_max_nodes = 64;
  int64_t heuristic_share = 4;
};

struct CbsOutcome {
  SolveStatus status = SolveStatus::kLimit;
  bool stopped = false;          // the ordering's Stop ended the search (status kLimit)
  std::string message;           // why it stopped, when not solved
  int cost = 0;                  // solved: the plan's team cost
  std::vector<TimedPath> paths;  // solved: one per drone
  int64_t high_expanded = 0;
  int64_t high_generated = 0;
  LowLevelStats low;
};

// Conflict-based search on the world's rules for a valid task: the root plans each drone in turn
// (against the earlier ones' plans); a node's plans without conflict are the answer; otherwise its
// conflict is split into one constraint per drone and each child replans that drone.
CbsOutcome SearchConstraintTree(const ShortestPaths& sp, const Task& task, const CbsLimits& limits,
                                CbsOrdering& ordering);

}  // namespace skylane::cbs
