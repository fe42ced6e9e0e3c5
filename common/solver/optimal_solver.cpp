#include "common/solver/optimal_solver.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <deque>
#include <functional>
#include <queue>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "common/core/rules.h"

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

struct LowLevelStats {
  int64_t expansions = 0;
  int64_t calls = 0;
  int64_t budget = 0;
};

// Where the other drones are, for tie-breaking among equally short paths (a "conflict avoidance
// table"): prefer the path that collides least with the current plans of the others.
class ConflictTable {
 public:
  ConflictTable(int num_nodes, const std::vector<Timeline>& others, bool vanish) : n_(num_nodes) {
    for (const Timeline& tl : others) {
      horizon_ = std::max(horizon_, tl.T());
      for (int t = 1; t <= tl.T(); ++t) {
        if (tl.at[t] != kNoNode) ++vertex_[Key(tl.at[t], t)];
      }
      for (int s = 0; s < tl.T(); ++s) {
        if (tl.fly_from[s] != kNoNode) ++flights_[FlightKey(tl.fly_from[s], tl.fly_to[s], s)];
      }
      if (!vanish && tl.T() >= 0) parked_.emplace_back(tl.goal, tl.T());
    }
  }
  int horizon() const { return horizon_; }
  bool empty() const { return vertex_.empty() && flights_.empty() && parked_.empty(); }
  // Conflicts of being AT v at time t.
  int At(NodeId v, int t) const {
    int c = 0;
    if (t <= horizon_) {
      auto it = vertex_.find(Key(v, t));
      if (it != vertex_.end()) c += it->second;
    }
    for (const auto& [g, T] : parked_) c += (g == v && t > T) ? 1 : 0;
    return c;
  }
  // Head-on conflicts of flying u->v during steps [t, t + k - 1].
  int Fly(NodeId u, NodeId v, int t, int k) const {
    if (flights_.empty()) return 0;
    int c = 0;
    for (int s = t; s < t + k && s < horizon_; ++s) {
      auto it = flights_.find(FlightKey(v, u, s));
      if (it != flights_.end()) c += it->second;
    }
    return c;
  }
  // Conflicts of parking at goal g from time t on (stay-at-goal): others passing g later.
  int ParkFrom(NodeId g, int t) const {
    int c = 0;
    for (int s = t + 1; s <= horizon_; ++s) {
      auto it = vertex_.find(Key(g, s));
      if (it != vertex_.end()) c += it->second;
    }
    return c;
  }

 private:
  int64_t Key(NodeId v, int t) const { return static_cast<int64_t>(t) * n_ + v; }
  int64_t FlightKey(NodeId u, NodeId v, int s) const {
    return (static_cast<int64_t>(s) * n_ + u) * n_ + v;
  }
  int n_;
  int horizon_ = 0;
  std::unordered_map<int64_t, int> vertex_;
  std::unordered_map<int64_t, int> flights_;
  std::vector<std::pair<NodeId, int>> parked_;
};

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
      // Rebuild the prefix, then (past the constraints) finish along a shortest path.
      std::vector<std::pair<NodeId, int>> states;
      for (int64_t k = key(u, t); k != -1; k = labels.at(k).parent) {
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

namespace {

struct JointOutcome {
  bool solved = false;
  bool limit = false;
  int cost = 0;
  std::vector<TimedPath> paths;
  int64_t expanded = 0;
};

// Joint-state A* (no time dimension: the world's rules do not depend on time) with the sum of
// the drones' remaining shortest-path distances as an admissible, consistent heuristic. Used
// when CBS runs out of its node budget (corridor and siding symmetries that make CBS explode).
JointOutcome JointAStar(const ShortestPaths& sp, const Task& task, bool vanish, int64_t max_states,
                        const std::function<bool()>& out_of_time) {
  const Graph& g = sp.graph();
  const int nn = g.NumNodes();
  const int na = task.NumDrones();
  JointOutcome out;
  // Position codes: 0 = arrived, 1 + v = AT v, then every (directed edge, progress) state.
  struct Code {
    NodeId node, next;
    int progress, k;
  };
  std::vector<Code> codes(1 + nn);
  for (NodeId v = 0; v < nn; ++v) codes[1 + v] = Code{v, kNoNode, 0, 0};
  std::vector<int> base(2 * g.NumEdges());
  for (EdgeId e = 0; e < g.NumEdges(); ++e) {
    const Edge& ed = g.edge(e);
    for (int dir = 0; dir < 2; ++dir) {
      base[2 * e + dir] = static_cast<int>(codes.size());
      const NodeId a = dir == 0 ? ed.u : ed.v, b = dir == 0 ? ed.v : ed.u;
      for (int p = 1; p < ed.steps; ++p) codes.push_back(Code{a, b, p, ed.steps});
    }
  }
  const uint64_t P = codes.size();
  long double space = 1;
  for (int i = 0; i < na; ++i) space *= static_cast<long double>(P);
  if (space > 1.8e19L) {
    out.limit = true;
    return out;
  }
  auto edge_code = [&](NodeId a, NodeId b, int p) {
    const EdgeId e = g.FindEdge(a, b);
    return base[2 * e + (g.edge(e).u == a ? 0 : 1)] + (p - 1);
  };
  std::vector<std::span<const int>> dist(na);
  for (int i = 0; i < na; ++i) dist[i] = sp.DistancesTo(task.goals[i]);
  auto h_of = [&](int i, int c) -> int {
    if (c == 0) return 0;
    const Code& x = codes[c];
    return x.next == kNoNode ? dist[i][x.node] : (x.k - x.progress) + dist[i][x.next];
  };
  auto pack = [&](const std::vector<int>& cs) {
    uint64_t key = 0;
    for (int i = na - 1; i >= 0; --i) key = key * P + static_cast<uint64_t>(cs[i]);
    return key;
  };
  auto unpack = [&](uint64_t key, std::vector<int>& cs) {
    for (int i = 0; i < na; ++i) {
      cs[i] = static_cast<int>(key % P);
      key /= P;
    }
  };
  std::vector<uint64_t> keys;
  std::vector<int> parent, gcost;
  std::vector<char> closed;
  std::unordered_map<uint64_t, int> index;
  struct Item {
    int f, g, id;
  };
  auto worse = [](const Item& a, const Item& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    return a.id > b.id;
  };
  std::priority_queue<Item, std::vector<Item>, decltype(worse)> open(worse);
  std::vector<int> cs(na), next(na), choice(na);
  for (int i = 0; i < na; ++i) cs[i] = 1 + task.starts[i];
  int h0 = 0;
  for (int i = 0; i < na; ++i) h0 += h_of(i, cs[i]);
  keys.push_back(pack(cs));
  parent.push_back(-1);
  gcost.push_back(0);
  closed.push_back(0);
  index.emplace(keys[0], 0);
  open.push(Item{h0, 0, 0});
  std::vector<std::vector<int>> options(na);
  std::vector<NodeId> legal;  // LegalActions scratch
  struct Flight {
    EdgeId edge;
    NodeId from;
  };
  std::vector<Flight> flights;
  while (!open.empty()) {
    const Item cur = open.top();
    open.pop();
    if (closed[cur.id] || cur.g != gcost[cur.id]) continue;
    closed[cur.id] = 1;
    if (++out.expanded > max_states || ((out.expanded & 1023) == 0 && out_of_time())) {
      out.limit = true;
      return out;
    }
    unpack(keys[cur.id], cs);
    int active = 0;
    for (int c : cs) active += c != 0;
    if (active == 0) {
      std::vector<std::vector<int>> chain;
      for (int id = cur.id; id != -1; id = parent[id]) {
        std::vector<int> x(na);
        unpack(keys[id], x);
        chain.push_back(x);
      }
      std::reverse(chain.begin(), chain.end());
      out.paths.assign(na, TimedPath{});
      for (int i = 0; i < na; ++i) {
        for (const auto& x : chain) {
          if (x[i] == 0) {
            out.paths[i].states.push_back(Position{task.goals[i], kNoNode, 0, 0});
            break;
          }
          const Code& c = codes[x[i]];
          out.paths[i].states.push_back(Position{c.node, c.next, c.progress, c.k});
        }
      }
      out.solved = true;
      out.cost = cur.g;
      return out;
    }
    for (int i = 0; i < na; ++i) {
      options[i].clear();
      const int c = cs[i];
      if (c == 0) {
        options[i].push_back(0);
      } else if (codes[c].next != kNoNode) {
        const Code& x = codes[c];
        options[i].push_back(x.progress + 1 >= x.k ? 1 + x.next : c + 1);
      } else {
        options[i].push_back(c);  // wait
        const NodeId u = codes[c].node;
        DroneState at;
        at.pos.node = u;
        LegalActions(g, at, &legal);
        for (const NodeId v : legal) {
          if (v == u || dist[i][v] >= kUnreachable) continue;
          options[i].push_back(g.Steps(u, v) == 1 ? 1 + v : edge_code(u, v, 1));
        }
      }
    }
    std::fill(choice.begin(), choice.end(), 0);
    while (true) {
      // Apply the joint choice, check the world's collision rules, then arrivals.
      flights.clear();
      for (int i = 0; i < na; ++i) {
        next[i] = options[i][choice[i]];
        if (cs[i] == 0 || next[i] == cs[i]) continue;
        const Code& from = codes[cs[i]];
        const NodeId a = from.node;
        const NodeId b =
            from.next != kNoNode
                ? from.next
                : (codes[next[i]].next != kNoNode ? codes[next[i]].next : codes[next[i]].node);
        flights.push_back(Flight{g.FindEdge(a, b), a});
      }
      bool ok = true;
      for (size_t x = 0; x < flights.size() && ok; ++x) {
        for (size_t y = x + 1; y < flights.size(); ++y) {
          if (flights[x].edge == flights[y].edge && flights[x].from != flights[y].from) {
            ok = false;
            break;
          }
        }
      }
      auto at_node = [&](int i) -> NodeId {
        if (next[i] == 0) return vanish ? kNoNode : task.goals[i];
        const Code& c = codes[next[i]];
        return c.next == kNoNode ? c.node : kNoNode;
      };
      for (int x = 0; x < na && ok; ++x) {
        const NodeId vx = at_node(x);
        if (vx == kNoNode) continue;
        for (int y = x + 1; y < na; ++y) {
          if (at_node(y) == vx) {
            ok = false;
            break;
          }
        }
      }
      if (ok) {
        int h = 0;
        for (int i = 0; i < na; ++i) {
          if (next[i] != 0 && codes[next[i]].next == kNoNode &&
              codes[next[i]].node == task.goals[i]) {
            next[i] = 0;
          }
          h += h_of(i, next[i]);
        }
        const int ng = cur.g + active;
        const uint64_t key = pack(next);
        auto [it, fresh] = index.try_emplace(key, static_cast<int>(keys.size()));
        if (fresh) {
          keys.push_back(key);
          parent.push_back(cur.id);
          gcost.push_back(ng);
          closed.push_back(0);
          open.push(Item{ng + h, ng, it->second});
        } else if (ng < gcost[it->second] && !closed[it->second]) {
          gcost[it->second] = ng;
          parent[it->second] = cur.id;
          open.push(Item{ng + h, ng, it->second});
        }
      }
      int i = 0;
      while (i < na && ++choice[i] == static_cast<int>(options[i].size())) choice[i++] = 0;
      if (i == na) break;
    }
  }
  return out;  // exhausted: no collision-free joint plan
}

}  // namespace

OptimalSolver::OptimalSolver(std::shared_ptr<const ShortestPaths> paths, SolverOptions options)
    : paths_(std::move(paths)), options_(options) {
  if (!paths_) throw std::invalid_argument("OptimalSolver needs shortest paths");
}

SolveResult OptimalSolver::Solve(const Task& task) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto thread_cpu_ms = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
  };
  const double cpu0 = thread_cpu_ms();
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
    result.cpu_ms = thread_cpu_ms() - cpu0;
    return result;
  };

  const bool use_joint = n <= options_.joint_max_drones;
  auto joint_fallback = [&]() {
    result.method = "joint-astar";
    const JointOutcome j = JointAStar(*paths_, task, vanish, options_.max_joint_states, [&] {
      return options_.time_limit_ms > 0.0 && elapsed_ms() > options_.time_limit_ms;
    });
    result.joint_expanded = j.expanded;
    if (j.solved) {
      result.cost = j.cost;
      result.paths = j.paths;
      return finish(SolveStatus::kSolved, "");
    }
    if (j.limit) return finish(SolveStatus::kLimit, "joint A* state or time limit reached");
    return finish(SolveStatus::kInfeasible, "joint A* exhausted every joint state");
  };
  std::deque<HighNode> nodes;  // a deque: plans stay put while children are added
  std::vector<Plan> root_plans(n);
  {
    AgentConstraints none;
    none.num_nodes = g.NumNodes();
    std::vector<Timeline> planned;
    for (int i = 0; i < n; ++i) {
      const ConflictTable cat(g.NumNodes(), planned, vanish);
      if (!PlanAgent(*paths_, task.starts[i], task.goals[i], none, cat, vanish, &low,
                     &root_plans[i])) {
        if (low.expansions > low.budget) return finish(SolveStatus::kLimit, "low-level budget");
        return finish(SolveStatus::kInfeasible,
                      "drone " + std::to_string(i) + " cannot reach its goal");
      }
      planned.push_back(MakeTimeline(root_plans[i], task.starts[i], task.goals[i]));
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
    if (use_joint && result.high_expanded >= options_.cbs_nodes_before_joint) {
      return joint_fallback();
    }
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
    const std::vector<Timeline> tls = timelines_of(plans);
    const int count = FindConflicts(tls, vanish, &fc);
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
      std::vector<Timeline> others;
      for (int i = 0; i < n; ++i) {
        if (i != a) others.push_back(tls[i]);
      }
      const ConflictTable cat(g.NumNodes(), others, vanish);
      if (!PlanAgent(*paths_, task.starts[a], task.goals[a], ac, cat, vanish, &low, &child.plan)) {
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
