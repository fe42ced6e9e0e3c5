#include "common/solver/space_time_astar.h"

#include <algorithm>
#include <queue>
#include <span>
#include <vector>

namespace skylane::cbs {

void BuildPlan(const ShortestPaths& sp, NodeId goal, std::vector<std::pair<NodeId, int>> states,
               Plan* out) {
  const Graph& g = sp.graph();
  std::reverse(states.begin(), states.end());
  NodeId x = states.back().first;
  int tx = states.back().second;
  while (x != goal) {
    const NodeId y = sp.NextHop(x, goal);
    tx += g.Steps(x, y);
    x = y;
    states.emplace_back(x, tx);
  }
  out->clear();
  for (size_t i = 1; i < states.size(); ++i) {
    out->push_back(
        Move{states[i - 1].first, states[i].first, states[i - 1].second, states[i].second});
  }
}

// Space-time A* for one drone: states (node, t), actions wait or fly a whole edge; arriving at
// the goal ends the path. Optimal for the constraints (consistent heuristic d(., goal); every
// path into (node, t) costs t); among optimal paths it takes one with the fewest conflicts with
// the other drones' plans (lexicographic (f, conflicts) order). Once t passes the last
// constrained time and the others' plans the rest is a plain shortest path, so the search space
// is finite and "no path" is detected.
bool PlanAgent(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
               const ConflictTable& cat, bool vanish, LowLevelStats* stats, Plan* out) {
  const Graph& g = sp.graph();
  const int n = g.NumNodes();
  const std::span<const int> h = sp.DistancesTo(goal);
  ++stats->calls;
  if (h[start] >= kUnreachable) return false;
  auto goal_ok = [&](int t) { return vanish ? !c.VertexBlocked(goal, t) : t > c.last_goal_time; };
  const int free_after = std::max(c.last_time, cat.horizon());
  struct Item {
    int f;
    int conflicts;
    int t;
    NodeId node;
  };
  auto worse = [](const Item& a, const Item& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.conflicts != b.conflicts) return a.conflicts > b.conflicts;
    if (a.t != b.t) return a.t < b.t;  // deeper first on ties
    return a.node > b.node;
  };
  std::priority_queue<Item, std::vector<Item>, decltype(worse)> open(worse);
  struct Label {
    int64_t parent;
    int conflicts;
  };
  std::unordered_map<int64_t, Label> labels;  // key(node, t) -> best label
  auto key = [n](NodeId v, int t) { return static_cast<int64_t>(t) * n + v; };
  auto relax = [&](NodeId v, int t, int64_t parent, int conflicts) {
    auto [it, fresh] = labels.try_emplace(key(v, t), Label{parent, conflicts});
    if (!fresh) {
      if (conflicts >= it->second.conflicts) return;
      it->second = Label{parent, conflicts};
    }
    open.push(Item{t + h[v], conflicts, t, v});
  };
  relax(start, 0, -1, 0);
  while (!open.empty()) {
    const Item cur = open.top();
    open.pop();
    const NodeId u = cur.node;
    const int t = cur.t;
    if (labels.at(key(u, t)).conflicts != cur.conflicts) continue;  // stale
    if (++stats->expansions > stats->budget) return false;
    if (u == goal || t > free_after) {
      // The prefix from the parent links, then (past the constraints) a shortest path.
      std::vector<std::pair<NodeId, int>> states;
      for (int64_t k = key(u, t); k != -1; k = labels.at(k).parent) {
        states.emplace_back(static_cast<NodeId>(k % n), static_cast<int>(k / n));
      }
      BuildPlan(sp, goal, std::move(states), out);
      return true;
    }
    const int64_t here = key(u, t);
    if (!c.VertexBlocked(u, t + 1)) relax(u, t + 1, here, cur.conflicts + cat.At(u, t + 1));
    for (const Neighbor& nb : g.Neighbors(u)) {
      const NodeId v = nb.node;
      const int ta = t + nb.steps;
      if (h[v] >= kUnreachable || c.StartBlocked(u, v, t) || c.VertexBlocked(v, ta)) continue;
      if (v == goal && !goal_ok(ta)) continue;
      int conflicts = cur.conflicts;
      if (!cat.empty()) {
        conflicts += cat.At(v, ta) + cat.Fly(u, v, t, nb.steps);
        if (!vanish && v == goal) conflicts += cat.ParkFrom(v, ta);
      }
      relax(v, ta, here, conflicts);
    }
  }
  return false;
}

}  // namespace skylane::cbs
