#include "common/solver/cbs_heuristic.h"

#include <algorithm>
#include <deque>
#include <functional>
#include <queue>

#include "common/solver/cbs_conflict.h"
#include "common/solver/conflict_table.h"

namespace skylane::cbs {

PairBound SolvePair(const ShortestPaths& sp, NodeId start_a, NodeId goal_a, NodeId start_b,
                    NodeId goal_b, const std::vector<Constraint>& ca,
                    const std::vector<Constraint>& cb, bool vanish, int64_t max_nodes,
                    int64_t max_low_expansions) {
  const Graph& g = sp.graph();
  const int num_nodes = g.NumNodes();
  const NodeId starts[2] = {start_a, start_b};
  const NodeId goals[2] = {goal_a, goal_b};
  const std::vector<Constraint>* base[2] = {&ca, &cb};
  PairBound r;
  LowLevelStats low;
  low.budget = max_low_expansions;
  struct Node {
    int parent = -1;
    Constraint constraint;  // its agent is 0 (drone a) or 1 (drone b)
    Plan plan;
    int cost = 0;
  };
  std::deque<Node> nodes;
  auto constraints_for = [&](int id, int agent, const Constraint& extra) {
    AgentConstraints ac;
    ac.num_nodes = num_nodes;
    for (const Constraint& c : *base[agent]) ac.Add(c, goals[agent]);
    ac.Add(extra, goals[agent]);
    for (int x = id; x > 0; x = nodes[x].parent) {
      if (nodes[x].constraint.agent == agent) ac.Add(nodes[x].constraint, goals[agent]);
    }
    return ac;
  };
  Plan root_plans[2];
  for (int i = 0; i < 2; ++i) {
    AgentConstraints ac;
    ac.num_nodes = num_nodes;
    for (const Constraint& c : *base[i]) ac.Add(c, goals[i]);
    std::vector<Timeline> others;
    if (i == 1) others.push_back(MakeTimeline(root_plans[0], starts[0], goals[0]));
    const ConflictTable cat(num_nodes, others, vanish);
    if (!PlanAgent(sp, starts[i], goals[i], ac, cat, vanish, &low, &root_plans[i])) {
      r.low_expansions = low.expansions;
      r.infeasible = low.expansions <= low.budget;  // else unknown: weight 0
      return r;
    }
  }
  r.cost_a = Arrival(root_plans[0]);
  r.cost_b = Arrival(root_plans[1]);
  r.individual = r.joint = r.cost_a + r.cost_b;
  auto plans_of = [&](int id) {
    const Plan* plans[2] = {nullptr, nullptr};
    for (int x = id; x > 0; x = nodes[x].parent) {
      const int a = nodes[x].constraint.agent;
      if (!plans[a]) plans[a] = &nodes[x].plan;
    }
    std::vector<Timeline> tls;
    for (int i = 0; i < 2; ++i) {
      tls.push_back(MakeTimeline(plans[i] ? *plans[i] : root_plans[i], starts[i], goals[i]));
    }
    return tls;
  };
  struct Item {
    int cost, conflicts, id;
  };
  auto worse = [](const Item& x, const Item& y) {
    if (x.cost != y.cost) return x.cost > y.cost;
    if (x.conflicts != y.conflicts) return x.conflicts > y.conflicts;
    return x.id < y.id;  // newer (deeper) first on ties
  };
  std::priority_queue<Item, std::vector<Item>, decltype(worse)> open(worse);
  nodes.emplace_back();
  nodes[0].cost = r.individual;
  open.push(Item{r.individual, 0, 0});
  int64_t expanded = 0;
  while (!open.empty()) {
    const Item item = open.top();
    open.pop();
    r.joint = item.cost;  // the smallest open cost: a lower bound on the pair's optimum
    if (expanded++ >= max_nodes) break;
    const std::vector<Timeline> tls = plans_of(item.id);
    FoundConflict fc;
    if (FindConflicts(tls, vanish, &fc) == 0) {
      r.exact = true;
      break;
    }
    std::array<Constraint, 2> children = SplitConflict(g, fc);
    children[0].agent = 0;
    children[1].agent = 1;
    bool out_of_budget = false;
    for (const Constraint& c : children) {
      const int a = c.agent;
      const AgentConstraints ac = constraints_for(item.id, a, c);
      const std::vector<Timeline> other{tls[1 - a]};
      const ConflictTable cat(num_nodes, other, vanish);
      Node child;
      if (!PlanAgent(sp, starts[a], goals[a], ac, cat, vanish, &low, &child.plan)) {
        if (low.expansions > low.budget) out_of_budget = true;
        continue;
      }
      child.parent = item.id;
      child.constraint = c;
      child.cost = Arrival(child.plan) + tls[1 - a].T();
      std::vector<Timeline> child_tls = tls;
      child_tls[a] = MakeTimeline(child.plan, starts[a], goals[a]);
      FoundConflict ignored;
      const int conflicts = FindConflicts(child_tls, vanish, &ignored);
      nodes.push_back(std::move(child));
      const int id = static_cast<int>(nodes.size()) - 1;
      open.push(Item{nodes[id].cost, conflicts, id});
    }
    if (out_of_budget) break;  // r.joint (this node's cost) stays a valid bound
  }
  if (open.empty() && !r.exact && expanded <= max_nodes && low.expansions <= low.budget) {
    // Every branch failed: no conflict-free pair of paths (r.joint is meaningless then).
    r.infeasible = true;
  }
  r.low_expansions = low.expansions;
  return r;
}

namespace {

// Exact minimum for one component by branch and bound; false when it ran out of steps.
bool CoverComponent(const std::vector<int>& verts, const std::vector<std::vector<int>>& w,
                    int64_t max_steps, int* best) {
  const int k = static_cast<int>(verts.size());
  std::vector<int> x(w.size(), -1);
  int64_t steps = 0;
  std::function<void(int, int)> rec = [&](int i, int sum) {
    if (sum >= *best || ++steps > max_steps) return;
    if (i == k) {
      *best = sum;
      return;
    }
    const int v = verts[i];
    int lo = 0, hi = 0;
    for (int u : verts) {
      if (w[v][u] <= 0) continue;
      if (x[u] >= 0) {
        lo = std::max(lo, w[v][u] - x[u]);
      } else {
        hi = std::max(hi, w[v][u]);
      }
    }
    hi = std::max(hi, lo);
    for (int val = lo; val <= hi && sum + val < *best; ++val) {
      x[v] = val;
      rec(i + 1, sum + val);
    }
    x[v] = -1;
  };
  rec(0, 0);
  return steps <= max_steps;
}

}  // namespace

int MinWeightedVertexCover(int num_vertices, const std::vector<std::tuple<int, int, int>>& edges) {
  std::vector<std::vector<int>> w(num_vertices, std::vector<int>(num_vertices, 0));
  std::vector<int> degree(num_vertices, 0);
  for (const auto& [a, b, weight] : edges) {
    if (weight <= 0 || a == b) continue;
    if (w[a][b] == 0) {
      ++degree[a];
      ++degree[b];
    }
    w[a][b] = w[b][a] = std::max(w[a][b], weight);
  }
  std::vector<int> component(num_vertices, -1);
  int total = 0;
  for (int s = 0; s < num_vertices; ++s) {
    if (component[s] >= 0 || degree[s] == 0) continue;
    std::vector<int> verts{s};
    component[s] = s;
    for (size_t i = 0; i < verts.size(); ++i) {
      for (int u = 0; u < num_vertices; ++u) {
        if (w[verts[i]][u] > 0 && component[u] < 0) {
          component[u] = s;
          verts.push_back(u);
        }
      }
    }
    if (verts.size() == 2) {
      total += w[verts[0]][verts[1]];
      continue;
    }
    std::sort(verts.begin(), verts.end(),
              [&](int a, int b) { return degree[a] != degree[b] ? degree[a] > degree[b] : a < b; });
    // An upper bound to start from: every vertex at its largest incident weight.
    int best = 0;
    for (int v : verts) best += *std::max_element(w[v].begin(), w[v].end());
    ++best;
    if (CoverComponent(verts, w, 200000, &best)) {
      total += best;
      continue;
    }
    // Too big to search: a greedy matching (disjoint edges each need their weight).
    std::vector<std::tuple<int, int, int>> local;
    for (int a : verts) {
      for (int b : verts) {
        if (a < b && w[a][b] > 0) local.emplace_back(w[a][b], a, b);
      }
    }
    std::sort(local.rbegin(), local.rend());
    std::vector<char> used(num_vertices, 0);
    for (const auto& [weight, a, b] : local) {
      if (used[a] || used[b]) continue;
      used[a] = used[b] = 1;
      total += weight;
    }
  }
  return total;
}

PairwiseHeuristic::Value PairwiseHeuristic::Evaluate(
    const std::vector<std::vector<Constraint>>& constraints, const std::vector<Timeline>& tls) {
  const int n = static_cast<int>(tls.size());
  Value v;
  v.individual.assign(n, -1);
  int count = 0;
  const std::vector<FoundConflict> pairs = ConflictsPerPair(tls, vanish_, &count);
  std::vector<std::tuple<int, int, int>> edges;
  auto sorted = [](std::vector<Constraint> cs) {
    std::sort(cs.begin(), cs.end(), [](const Constraint& x, const Constraint& y) {
      return std::tie(x.vertex, x.u, x.v, x.t1, x.t2) < std::tie(y.vertex, y.u, y.v, y.t1, y.t2);
    });
    return cs;
  };
  std::string key;
  auto append = [&key](int x) { key.append(reinterpret_cast<const char*>(&x), sizeof x); };
  for (const FoundConflict& fc : pairs) {
    const int a = fc.a, b = fc.b;
    const std::vector<Constraint> ca = sorted(constraints[a]);
    const std::vector<Constraint> cb = sorted(constraints[b]);
    key.clear();
    append(a);
    append(b);
    for (const auto* cs : {&ca, &cb}) {
      append(static_cast<int>(cs->size()));
      for (const Constraint& c : *cs) {
        append(c.vertex ? 1 : 0);
        append(c.u);
        append(c.v);
        append(c.t1);
        append(c.t2);
      }
    }
    auto it = cache_.find(key);
    if (it != cache_.end()) {
      ++stats_.cache_hits;
    } else if (main_ && stats_.low_expansions > share_ * main_->expansions + kFloor) {
      v.weights.emplace_back(a, b, 0);
      continue;
    } else {
      ++stats_.sub_solves;
      PairBound pb = SolvePair(sp_, task_.starts[a], task_.goals[a], task_.starts[b],
                               task_.goals[b], ca, cb, vanish_, pair_max_nodes_, pair_max_low_);
      stats_.low_expansions += pb.low_expansions;
      it = cache_.emplace(key, pb).first;
    }
    const PairBound& pb = it->second;
    if (pb.infeasible) {
      v.infeasible = true;
      return v;
    }
    if (pb.individual > 0) {
      v.individual[a] = pb.cost_a;
      v.individual[b] = pb.cost_b;
    }
    const int weight = std::max(0, pb.Weight());
    v.weights.emplace_back(a, b, weight);
    if (weight > 0) edges.emplace_back(a, b, weight);
  }
  v.h = MinWeightedVertexCover(n, edges);
  return v;
}

}  // namespace skylane::cbs
