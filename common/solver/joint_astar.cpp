#include "common/solver/joint_astar.h"

#include <algorithm>
#include <queue>
#include <unordered_map>
#include <vector>

#include "common/core/rules.h"

namespace skylane::cbs {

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

}  // namespace skylane::cbs
