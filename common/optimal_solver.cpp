#include "common/optimal_solver.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <queue>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace skylane {

const char* ToString(SolveStatus s) {
  switch (s) {
    case SolveStatus::kSolved:
      return "solved";
    case SolveStatus::kLimit:
      return "limit";
    case SolveStatus::kInfeasible:
      return "infeasible";
  }
  return "?";
}

namespace {

// One action in a plan: a wait (from == to, end == start + 1) or a whole edge flight.
struct Move {
  NodeId from = kNoNode;
  NodeId to = kNoNode;
  int start = 0;
  int end = 0;
};
using Plan = std::vector<Move>;

int Arrival(const Plan& p) { return p.empty() ? 0 : p.back().end; }

// A CBS constraint on one drone: not AT `u` at time t1 (vertex), or not starting the flight
// u->v at any time in [t1, t2] (range; a one-step vertex swap is the range [t, t]).
struct Constraint {
  bool vertex = true;
  DroneId agent = kNoDrone;
  NodeId u = kNoNode;
  NodeId v = kNoNode;
  int t1 = 0;
  int t2 = 0;
};

struct AgentConstraints {
  int num_nodes = 0;
  std::unordered_set<int64_t> vertex;                                    // t * |V| + node
  std::unordered_map<int64_t, std::vector<std::pair<int, int>>> ranges;  // u * |V| + v
  int last_time = -1;       // no constraint mentions a later time (vertex t, range start t2)
  int last_goal_time = -1;  // latest vertex constraint on the goal (stay-at-goal arrivals)

  void Add(const Constraint& c, NodeId goal) {
    if (c.vertex) {
      vertex.insert(static_cast<int64_t>(c.t1) * num_nodes + c.u);
      last_time = std::max(last_time, c.t1);
      if (c.u == goal) last_goal_time = std::max(last_goal_time, c.t1);
    } else {
      ranges[static_cast<int64_t>(c.u) * num_nodes + c.v].emplace_back(c.t1, c.t2);
      last_time = std::max(last_time, c.t2);
    }
  }
  bool VertexBlocked(NodeId n, int t) const {
    return !vertex.empty() && vertex.count(static_cast<int64_t>(t) * num_nodes + n) > 0;
  }
  bool StartBlocked(NodeId u, NodeId v, int t) const {
    if (ranges.empty()) return false;
    auto it = ranges.find(static_cast<int64_t>(u) * num_nodes + v);
    if (it == ranges.end()) return false;
    for (const auto& [a, b] : it->second) {
      if (t >= a && t <= b) return true;
    }
    return false;
  }
};

struct LowLevelStats {
  int64_t expansions = 0;
  int64_t calls = 0;
  int64_t budget = 0;
};

// Space-time A* for one drone: states (node, t), actions wait or fly a whole edge; arriving at
// the goal ends the path. Optimal for the constraints (consistent heuristic d(., goal); every
// path into (node, t) costs t). Once t passes the last constrained time the rest is a plain
// shortest path, so the search space is finite and "no path" is detected.
bool PlanAgent(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
               bool vanish, LowLevelStats* stats, Plan* out) {
  const Graph& g = sp.graph();
  const int n = g.NumNodes();
  const std::span<const int> h = sp.DistancesTo(goal);
  ++stats->calls;
  if (h[start] >= kUnreachable) return false;
  auto goal_ok = [&](int t) { return vanish ? !c.VertexBlocked(goal, t) : t > c.last_goal_time; };
  struct Item {
    int f;
    int t;
    NodeId node;
  };
  auto worse = [](const Item& a, const Item& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.t != b.t) return a.t < b.t;  // deeper first on ties
    return a.node > b.node;
  };
  std::priority_queue<Item, std::vector<Item>, decltype(worse)> open(worse);
  std::unordered_map<int64_t, int64_t> parent;  // key(node, t) -> key(parent)
  auto key = [n](NodeId v, int t) { return static_cast<int64_t>(t) * n + v; };
  parent.emplace(key(start, 0), -1);
  open.push(Item{h[start], 0, start});
  while (!open.empty()) {
    const Item cur = open.top();
    open.pop();
    if (++stats->expansions > stats->budget) return false;
    const NodeId u = cur.node;
    const int t = cur.t;
    if (u == goal || t > c.last_time) {
      // Rebuild the prefix, then (past the constraints) finish along a shortest path.
      std::vector<std::pair<NodeId, int>> states;
      for (int64_t k = key(u, t); k != -1; k = parent.at(k)) {
        states.emplace_back(static_cast<NodeId>(k % n), static_cast<int>(k / n));
      }
      std::reverse(states.begin(), states.end());
      NodeId x = u;
      int tx = t;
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
      return true;
    }
    // Wait.
    if (!c.VertexBlocked(u, t + 1) && parent.emplace(key(u, t + 1), key(u, t)).second) {
      open.push(Item{t + 1 + h[u], t + 1, u});
    }
    for (const Neighbor& nb : g.Neighbors(u)) {
      const NodeId v = nb.node;
      const int ta = t + nb.steps;
      if (h[v] >= kUnreachable || c.StartBlocked(u, v, t) || c.VertexBlocked(v, ta)) continue;
      if (v == goal && !goal_ok(ta)) continue;
      if (parent.emplace(key(v, ta), key(u, t)).second) open.push(Item{ta + h[v], ta, v});
    }
  }
  return false;
}

// Where each drone is at every time: AT a node or flying (from, to, start of the flight).
struct Timeline {
  std::vector<NodeId> at;  // size T+1; kNoNode while on an edge
  std::vector<NodeId> fly_from, fly_to;
  std::vector<int> fly_start;  // per step s (s -> s+1), size T; fly_from = kNoNode when waiting
  NodeId goal = kNoNode;
  int T() const { return static_cast<int>(at.size()) - 1; }
};

Timeline MakeTimeline(const Plan& p, NodeId start, NodeId goal) {
  Timeline tl;
  const int T = Arrival(p);
  tl.goal = goal;
  tl.at.assign(T + 1, kNoNode);
  tl.fly_from.assign(T, kNoNode);
  tl.fly_to.assign(T, kNoNode);
  tl.fly_start.assign(T, -1);
  tl.at[0] = start;
  for (const Move& m : p) {
    tl.at[m.end] = m.to;
    if (m.from == m.to) continue;
    for (int s = m.start; s < m.end; ++s) {
      tl.fly_from[s] = m.from;
      tl.fly_to[s] = m.to;
      tl.fly_start[s] = m.start;
    }
  }
  return tl;
}

struct FoundConflict {
  bool vertex = true;
  DroneId a = kNoDrone, b = kNoDrone;
  int time = 0;        // vertex: time; edge: the first shared step s
  NodeId u = kNoNode;  // vertex node; edge: a flies u->v, b flies v->u
  NodeId v = kNoNode;
  int ta = 0, tb = 0;  // edge: flight start times
};

// Earliest conflict (and the number of conflicting (pair, time) entries, for tie-breaking).
int FindConflicts(const std::vector<Timeline>& tls, bool vanish, FoundConflict* first) {
  const int n = static_cast<int>(tls.size());
  int horizon = 0;
  for (const auto& tl : tls) horizon = std::max(horizon, tl.T());
  auto pos = [&](int i, int t) -> NodeId {
    const Timeline& tl = tls[i];
    if (t <= tl.T()) return tl.at[t];
    return vanish ? kNoNode : tl.goal;
  };
  int count = 0;
  bool found = false;
  for (int t = 1; t <= horizon; ++t) {
    const int s = t - 1;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const Timeline& A = tls[a];
        const Timeline& B = tls[b];
        if (s < A.T() && s < B.T() && A.fly_from[s] != kNoNode && B.fly_from[s] != kNoNode &&
            A.fly_from[s] == B.fly_to[s] && A.fly_to[s] == B.fly_from[s]) {
          ++count;
          if (!found) {
            found = true;
            *first = FoundConflict{
                false, a, b, s, A.fly_from[s], A.fly_to[s], A.fly_start[s], B.fly_start[s]};
          }
        }
        const NodeId pa = pos(a, t);
        if (pa != kNoNode && pa == pos(b, t)) {
          ++count;
          if (!found) {
            found = true;
            *first = FoundConflict{true, a, b, t, pa, kNoNode, 0, 0};
          }
        }
      }
    }
  }
  return count;
}

TimedPath ToTimedPath(const Plan& p, NodeId start) {
  TimedPath path;
  path.states.resize(Arrival(p) + 1);
  path.states[0] = Position{start, kNoNode, 0, 0};
  for (const Move& m : p) {
    const int k = m.end - m.start;
    for (int j = 1; j < k; ++j) path.states[m.start + j] = Position{m.from, m.to, j, k};
    path.states[m.end] = Position{m.to, kNoNode, 0, 0};
  }
  return path;
}

struct HighNode {
  int parent = -1;
  Constraint constraint;  // the constraint added by this node (none at the root)
  Plan plan;              // the replanned path of constraint.agent
  int cost = 0;
  int conflicts = 0;
  int depth = 0;
};

}  // namespace

OptimalSolver::OptimalSolver(std::shared_ptr<const ShortestPaths> paths, SolverOptions options)
    : paths_(std::move(paths)), options_(options) {
  if (!paths_) throw std::invalid_argument("OptimalSolver needs shortest paths");
}

SolveResult OptimalSolver::Solve(const Task& task) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const Graph& g = paths_->graph();
  const std::string problem = ValidateTask(task, g.NumNodes());
  if (!problem.empty()) throw std::invalid_argument("OptimalSolver: invalid task: " + problem);
  const int n = task.NumDrones();
  const bool vanish = options_.vanish_at_goal;
  SolveResult result;
  LowLevelStats low;
  low.budget = options_.max_low_expansions;
  auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  auto finish = [&](SolveStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.low_expansions = low.expansions;
    result.low_calls = low.calls;
    result.ms = elapsed_ms();
    return result;
  };

  std::deque<HighNode> nodes;  // a deque: plans stay put while children are added
  std::vector<Plan> root_plans(n);
  {
    AgentConstraints none;
    none.num_nodes = g.NumNodes();
    for (int i = 0; i < n; ++i) {
      if (!PlanAgent(*paths_, task.starts[i], task.goals[i], none, vanish, &low, &root_plans[i])) {
        if (low.expansions > low.budget) return finish(SolveStatus::kLimit, "low-level budget");
        return finish(SolveStatus::kInfeasible,
                      "drone " + std::to_string(i) + " cannot reach its goal");
      }
    }
  }
  auto plans_of = [&](int id) {
    std::vector<const Plan*> plans(n, nullptr);
    for (int x = id; x > 0; x = nodes[x].parent) {
      const DroneId a = nodes[x].constraint.agent;
      if (!plans[a]) plans[a] = &nodes[x].plan;
    }
    for (int i = 0; i < n; ++i) {
      if (!plans[i]) plans[i] = &root_plans[i];
    }
    return plans;
  };
  auto timelines_of = [&](const std::vector<const Plan*>& plans) {
    std::vector<Timeline> tls;
    tls.reserve(n);
    for (int i = 0; i < n; ++i)
      tls.push_back(MakeTimeline(*plans[i], task.starts[i], task.goals[i]));
    return tls;
  };
  struct OpenItem {
    int cost, conflicts, depth, id;
  };
  auto worse = [](const OpenItem& a, const OpenItem& b) {
    if (a.cost != b.cost) return a.cost > b.cost;
    if (a.conflicts != b.conflicts) return a.conflicts > b.conflicts;
    if (a.depth != b.depth) return a.depth < b.depth;
    return a.id > b.id;
  };
  std::priority_queue<OpenItem, std::vector<OpenItem>, decltype(worse)> open(worse);
  {
    HighNode root;
    for (const Plan& p : root_plans) root.cost += Arrival(p);
    std::vector<const Plan*> plans(n);
    for (int i = 0; i < n; ++i) plans[i] = &root_plans[i];
    FoundConflict fc;
    root.conflicts = FindConflicts(timelines_of(plans), vanish, &fc);
    nodes.push_back(std::move(root));
    open.push(OpenItem{nodes[0].cost, nodes[0].conflicts, 0, 0});
    result.high_generated = 1;
  }
  while (!open.empty()) {
    const OpenItem item = open.top();
    open.pop();
    if (result.high_expanded >= options_.max_high_nodes) {
      return finish(SolveStatus::kLimit,
                    "node limit " + std::to_string(options_.max_high_nodes) + " reached");
    }
    if (options_.time_limit_ms > 0.0 && elapsed_ms() > options_.time_limit_ms) {
      return finish(SolveStatus::kLimit, "time limit reached");
    }
    ++result.high_expanded;
    const std::vector<const Plan*> plans = plans_of(item.id);
    FoundConflict fc;
    const int count = FindConflicts(timelines_of(plans), vanish, &fc);
    if (count == 0) {
      result.cost = item.cost;
      result.paths.clear();
      for (int i = 0; i < n; ++i) result.paths.push_back(ToTimedPath(*plans[i], task.starts[i]));
      return finish(SolveStatus::kSolved, "");
    }
    Constraint children[2];
    if (fc.vertex) {
      children[0] = Constraint{true, fc.a, fc.u, kNoNode, fc.time, fc.time};
      children[1] = Constraint{true, fc.b, fc.u, kNoNode, fc.time, fc.time};
    } else {
      const int k = g.Steps(fc.u, fc.v);
      children[0] = Constraint{false, fc.a, fc.u, fc.v, fc.ta, fc.tb + k - 1};
      children[1] = Constraint{false, fc.b, fc.v, fc.u, fc.tb, fc.ta + k - 1};
    }
    for (const Constraint& c : children) {
      const DroneId a = c.agent;
      AgentConstraints ac;
      ac.num_nodes = g.NumNodes();
      ac.Add(c, task.goals[a]);
      for (int x = item.id; x > 0; x = nodes[x].parent) {
        if (nodes[x].constraint.agent == a) ac.Add(nodes[x].constraint, task.goals[a]);
      }
      HighNode child;
      if (!PlanAgent(*paths_, task.starts[a], task.goals[a], ac, vanish, &low, &child.plan)) {
        if (low.expansions > low.budget) {
          return finish(SolveStatus::kLimit, "low-level expansion limit reached");
        }
        continue;  // this branch has no solution
      }
      child.parent = item.id;
      child.constraint = c;
      child.depth = nodes[item.id].depth + 1;
      child.cost = item.cost - Arrival(*plans[a]) + Arrival(child.plan);
      std::vector<const Plan*> child_plans = plans;
      child_plans[a] = &child.plan;
      FoundConflict ignored;
      child.conflicts = FindConflicts(timelines_of(child_plans), vanish, &ignored);
      nodes.push_back(std::move(child));
      const int id = static_cast<int>(nodes.size()) - 1;
      open.push(OpenItem{nodes[id].cost, nodes[id].conflicts, nodes[id].depth, id});
      ++result.high_generated;
    }
  }
  return finish(SolveStatus::kInfeasible, "every branch of the constraint tree is infeasible");
}

}  // namespace skylane
