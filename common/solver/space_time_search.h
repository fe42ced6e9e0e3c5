// The CBS low levels' space-time A* (relax, expand, path rebuild), parameterised by its open list.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

#include "common/core/graph.h"
#include "common/core/types.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_plan.h"
#include "common/solver/conflict_table.h"

namespace skylane::cbs {

struct LowLevelStats {
  int64_t expansions = 0;
  int64_t calls = 0;
  int64_t budget = 0;
};

// What the search knows of a reached state (node, t), keyed t * |V| + node.
struct StateLabel {
  int64_t parent = -1;  // the key of the state it was reached from (-1: the start)
  int conflicts = 0;    // conflicts with the others' plans along the best path found into it
  bool closed = false;  // expanded, never to be improved again (set by an open list that says so)
};
using StateLabels = std::unordered_map<int64_t, StateLabel>;

// The plan through `states` (node, time), listed from the last state back to the start as the
// parent links give them, finished from the last state along a shortest path to `goal`.
void BuildPlan(const ShortestPaths& sp, NodeId goal, std::vector<std::pair<NodeId, int>> states,
               Plan* out);

// Space-time A* for one drone under its constraints: states (node, t), actions wait or fly a
// whole edge, arriving at the goal ends the path; once t passes the last constrained time and
// the others' plans (the conflict table's horizon) the rest is a plain shortest path, so the
// search space is finite and "no path" is detected. A state is relaxed when first reached or
// reached again with fewer conflicts (unless closed); which state is expanded next is the open
// list's choice:
//   bool empty() const;
//   void Push(int64_t key, int f, int t, NodeId v, int conflicts, bool fresh);
//       (v, t) reached first (fresh) or again with fewer conflicts; f = t + d(v, goal)
//   bool Pop(StateLabels& labels, int64_t* key, int* conflicts);
//       takes the next entry; false when it is stale (nothing is expanded then); may close it
//   void Expanded(const StateLabels& labels);  // after the popped state's successors
// Every expansion counts against stats->budget (false once it is passed).
template <class OpenList>
bool SpaceTimeSearch(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
                     const ConflictTable& cat, bool vanish, OpenList& open, LowLevelStats* stats,
                     Plan* out) {
  const Graph& g = sp.graph();
  const int n = g.NumNodes();
  const std::span<const int> h = sp.DistancesTo(goal);
  ++stats->calls;
  if (h[start] >= kUnreachable) return false;
  auto goal_ok = [&](int t) { return vanish ? !c.VertexBlocked(goal, t) : t > c.last_goal_time; };
  const int free_after = std::max(c.last_time, cat.horizon());
  auto key = [n](NodeId v, int t) { return static_cast<int64_t>(t) * n + v; };
  StateLabels labels;
  auto relax = [&](NodeId v, int t, int64_t parent, int conflicts) {
    const int64_t k = key(v, t);
    auto [it, fresh] = labels.try_emplace(k, StateLabel{parent, conflicts, false});
    if (!fresh) {
      if (it->second.closed || conflicts >= it->second.conflicts) return;
      it->second.parent = parent;
      it->second.conflicts = conflicts;
    }
    open.Push(k, t + h[v], t, v, conflicts, fresh);
  };
  relax(start, 0, -1, 0);
  while (!open.empty()) {
    int64_t k = 0;
    int conf = 0;
    if (!open.Pop(labels, &k, &conf)) continue;  // stale
    if (++stats->expansions > stats->budget) return false;
    const NodeId u = static_cast<NodeId>(k % n);
    const int t = static_cast<int>(k / n);
    if (u == goal || t > free_after) {
      // The prefix from the parent links, then (past the constraints) a shortest path.
      std::vector<std::pair<NodeId, int>> states;
      for (int64_t x = k; x != -1; x = labels.at(x).parent) {
        states.emplace_back(static_cast<NodeId>(x % n), static_cast<int>(x / n));
      }
      BuildPlan(sp, goal, std::move(states), out);
      return true;
    }
    if (!c.VertexBlocked(u, t + 1)) relax(u, t + 1, k, conf + cat.At(u, t + 1));
    for (const Neighbor& nb : g.Neighbors(u)) {
      const NodeId v = nb.node;
      const int ta = t + nb.steps;
      if (h[v] >= kUnreachable || c.StartBlocked(u, v, t) || c.VertexBlocked(v, ta)) continue;
      if (v == goal && !goal_ok(ta)) continue;
      int conflicts = conf;
      if (!cat.empty()) {
        conflicts += cat.At(v, ta) + cat.Fly(u, v, t, nb.steps);
        if (!vanish && v == goal) conflicts += cat.ParkFrom(v, ta);
      }
      relax(v, ta, k, conflicts);
    }
    open.Expanded(labels);
  }
  return false;
}

}  // namespace skylane::cbs
