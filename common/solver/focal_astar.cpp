#include "common/solver/focal_astar.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <span>
#include <tuple>
#include <unordered_map>
#include <vector>

namespace skylane::cbs {

bool PlanAgentFocal(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
                    const ConflictTable& cat, bool vanish, double weight, LowLevelStats* stats,
                    Plan* out, int* lower_bound) {
  const Graph& g = sp.graph();
  const int n = g.NumNodes();
  const std::span<const int> h = sp.DistancesTo(goal);
  ++stats->calls;
  if (h[start] >= kUnreachable) return false;
  auto goal_ok = [&](int t) { return vanish ? !c.VertexBlocked(goal, t) : t > c.last_goal_time; };
  const int free_after = std::max(c.last_time, cat.horizon());
  auto key = [n](NodeId v, int t) { return static_cast<int64_t>(t) * n + v; };
  struct Label {
    int64_t parent;
    int conflicts;
    bool closed;
  };
  std::unordered_map<int64_t, Label> labels;
  // open: every unexpanded state by (f, key); f = t + h is fixed per state. focal: the states
  // with f <= weight * f_min by (conflicts, f, deeper first, key); stale entries are skipped.
  std::set<std::pair<int, int64_t>> open;
  std::set<std::tuple<int, int, int, int64_t>> focal;
  auto limit = [weight](int f_min) {
    return static_cast<int>(std::floor(weight * static_cast<double>(f_min) + 1e-9));
  };
  int f_min = h[start];
  auto relax = [&](NodeId v, int t, int64_t parent, int conflicts) {
    const int64_t k = key(v, t);
    auto [it, fresh] = labels.try_emplace(k, Label{parent, conflicts, false});
    if (!fresh) {
      if (it->second.closed || conflicts >= it->second.conflicts) return;
      it->second.parent = parent;
      it->second.conflicts = conflicts;
    } else {
      open.emplace(t + h[v], k);
    }
    if (t + h[v] <= limit(f_min)) focal.emplace(conflicts, t + h[v], -t, k);
  };
  relax(start, 0, -1, 0);
  while (!open.empty()) {
    const int new_min = open.begin()->first;
    if (new_min > f_min) {
      for (auto it = open.upper_bound({limit(f_min), INT64_MAX});
           it != open.end() && it->first <= limit(new_min); ++it) {
        focal.emplace(labels.at(it->second).conflicts, it->first, -static_cast<int>(it->second / n),
                      it->second);
      }
      f_min = new_min;
    }
    const auto [conf, f, neg_t, k] = *focal.begin();
    focal.erase(focal.begin());
    Label& label = labels.at(k);
    if (label.closed || label.conflicts != conf) continue;  // stale
    label.closed = true;
    open.erase({f, k});
    if (++stats->expansions > stats->budget) return false;
    const NodeId u = static_cast<NodeId>(k % n);
    const int t = -neg_t;
    if (u == goal || t > free_after) {
      *lower_bound = f_min;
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
    if (focal.empty() && !open.empty()) {
      const auto& [of, ok] = *open.begin();
      focal.emplace(labels.at(ok).conflicts, of, -static_cast<int>(ok / n), ok);
    }
  }
  return false;
}

}  // namespace skylane::cbs
