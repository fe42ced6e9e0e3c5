// The CBS high-level heuristic: pairwise dependencies (WDG) from cached two-drone sub-solves.
#pragma once

#include <cstdint>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "common/core/task.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_timeline.h"
#include "common/solver/space_time_astar.h"

namespace skylane::cbs {

// Drones a and b under their constraints: a lower bound on their joint optimum (exact when
// `exact`), and the sum of their two individual optima under the same constraints.
struct PairBound {
  int joint = 0;       // <= the cheapest conflict-free pair of paths
  int individual = 0;  // optimum of a + optimum of b, each alone
  int cost_a = 0, cost_b = 0;
  bool exact = false;       // joint is the pair's optimum (the sub-solve finished)
  bool infeasible = false;  // the two cannot both reach their goals under these constraints
  int64_t low_expansions = 0;
  int Weight() const { return joint - individual; }
};

// A two-drone CBS under the given constraints, with at most max_nodes constraint-tree nodes and
// max_low_expansions space-time A* expansions; when it stops early, joint is the smallest cost in
// its open list (still a lower bound on the pair's optimum).
PairBound SolvePair(const ShortestPaths& sp, NodeId start_a, NodeId goal_a, NodeId start_b,
                    NodeId goal_b, const std::vector<Constraint>& ca,
                    const std::vector<Constraint>& cb, bool vanish, int64_t max_nodes,
                    int64_t max_low_expansions);

// The smallest sum of non-negative integer vertex values x with x_a + x_b >= w for every edge
// (a, b, w): exact by branch and bound on each connected component, or (for a component whose
// search exceeds its step budget) the weight of a greedy matching, which is never more.
int MinWeightedVertexCover(int num_vertices, const std::vector<std::tuple<int, int, int>>& edges);

struct HeuristicStats {
  int64_t sub_solves = 0;
  int64_t cache_hits = 0;
  int64_t low_expansions = 0;  // space-time A* expansions spent in sub-solves
};

// The weighted dependency graph heuristic (WDG, as in CBSH2 / EECBS) for a constraint-tree node:
// for every pair of drones whose current plans conflict, the extra cost w_ab their joint optimum
// needs over their individual optima (a two-drone sub-solve, cached per pair and constraint
// sets); h = the minimum weighted vertex cover of those edges. Admissible: the node's optimum
// is at least the sum of the individual optima plus h.
class PairwiseHeuristic {
 public:
  // The sub-solves may spend `share` times the main search's space-time A* expansions (`main`,
  // read at every evaluation; nullptr: no limit) plus kFloor; past that, pairs not in the cache
  // count as independent (weight 0: still admissible, only weaker). This keeps the heuristic from
  // multiplying the cost of a search that cannot end (e.g. an infeasible stay-at-goal task).
  static constexpr int64_t kFloor = 200000;
  PairwiseHeuristic(const ShortestPaths& sp, const Task& task, bool vanish,
                    const LowLevelStats* main, int64_t share = 4, int64_t pair_max_nodes = 64,
                    int64_t pair_max_low_expansions = 200000)
      : sp_(sp),
        task_(task),
        vanish_(vanish),
        main_(main),
        share_(share),
        pair_max_nodes_(pair_max_nodes),
        pair_max_low_(pair_max_low_expansions) {}

  struct Value {
    int h = 0;                // admissible extra cost over the individual optima
    bool infeasible = false;  // some pair has no conflict-free pair of paths: prune the node
    // Per drone: its exact individual optimum where a sub-solve computed it, else -1.
    std::vector<int> individual;
    // Per conflicting pair (a < b): its weight, for choosing which conflict to split.
    std::vector<std::tuple<int, int, int>> weights;
  };
  // constraints[i]: drone i's constraints in the node (any order); tls: the node's plans.
  Value Evaluate(const std::vector<std::vector<Constraint>>& constraints,
                 const std::vector<Timeline>& tls);
  const HeuristicStats& stats() const { return stats_; }
  size_t cache_size() const { return cache_.size(); }

 private:
  const ShortestPaths& sp_;
  const Task& task_;
  bool vanish_;
  const LowLevelStats* main_;
  int64_t share_;
  int64_t pair_max_nodes_;
  int64_t pair_max_low_;
  std::unordered_map<std::string, PairBound> cache_;
  HeuristicStats stats_;
};

// Each drone's constraints in a constraint-tree node: walk the parent chain from `id` (node 0,
// the root, holds none); Node has `parent` and `constraint`.
template <class Nodes>
std::vector<std::vector<Constraint>> ConstraintsOf(const Nodes& nodes, int id, int num_drones) {
  std::vector<std::vector<Constraint>> out(num_drones);
  for (int x = id; x > 0; x = nodes[x].parent) {
    out[nodes[x].constraint.agent].push_back(nodes[x].constraint);
  }
  return out;
}

}  // namespace skylane::cbs
