#include "common/solver/joint_search.h"

#include <algorithm>
#include <functional>
#include <map>
#include <queue>
#include <stdexcept>
#include <vector>

namespace skylane {
namespace {

// Per drone: done (arrived) flag, node, next (kNoNode at a node), progress.
struct Agent {
  int done = 0;
  NodeId node = kNoNode;
  NodeId next = kNoNode;
  int progress = 0;
  auto operator<=>(const Agent&) const = default;
};
using Joint = std::vector<Agent>;

}  // namespace

JointSearchResult JointOptimalCost(const Graph& g, const Task& task, bool vanish,
                                   int64_t max_states) {
  const std::string problem = ValidateTask(task, g.NumNodes());
  if (!problem.empty()) throw std::invalid_argument("JointOptimalCost: " + problem);
  const int n = task.NumDrones();
  JointSearchResult result;
  Joint start(n);
  for (int i = 0; i < n; ++i) start[i] = Agent{0, task.starts[i], kNoNode, 0};
  std::map<Joint, int> dist;
  using Item = std::pair<int, Joint>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[start] = 0;
  open.emplace(0, start);
  while (!open.empty()) {
    auto [d, s] = open.top();
    open.pop();
    if (dist[s] != d) continue;
    if (std::all_of(s.begin(), s.end(), [](const Agent& a) { return a.done; })) {
      result.solved = true;
      result.cost = d;
      return result;
    }
    if (++result.states > max_states) {
      result.limit = true;
      return result;
    }
    int active = 0;
    for (const Agent& a : s) active += a.done ? 0 : 1;
    // Choices per drone: the node it names (only drones at nodes choose).
    std::vector<std::vector<NodeId>> choices(n);
    for (int i = 0; i < n; ++i) {
      const Agent& a = s[i];
      if (a.done || a.next != kNoNode) {
        choices[i] = {kNoNode};
        continue;
      }
      choices[i].push_back(a.node);
      for (const Neighbor& nb : g.Neighbors(a.node)) choices[i].push_back(nb.node);
    }
    std::vector<NodeId> pick(n);
    std::function<void(int)> rec = [&](int i) {
      if (i < n) {
        for (NodeId c : choices[i]) {
          pick[i] = c;
          rec(i + 1);
        }
        return;
      }
      Joint t = s;
      struct Flight {
        EdgeId edge;
        NodeId from;
      };
      std::vector<Flight> flights;
      for (int j = 0; j < n; ++j) {
        Agent& a = t[j];
        if (a.done) continue;
        if (a.next != kNoNode) {
          flights.push_back({g.FindEdge(a.node, a.next), a.node});
          const int k = g.Steps(a.node, a.next);
          if (++a.progress >= k) a = Agent{0, a.next, kNoNode, 0};
          continue;
        }
        if (pick[j] == a.node) continue;
        const int k = g.Steps(a.node, pick[j]);
        flights.push_back({g.FindEdge(a.node, pick[j]), a.node});
        a = k == 1 ? Agent{0, pick[j], kNoNode, 0} : Agent{0, a.node, pick[j], 1};
      }
      for (size_t x = 0; x < flights.size(); ++x) {
        for (size_t y = x + 1; y < flights.size(); ++y) {
          if (flights[x].edge == flights[y].edge && flights[x].from != flights[y].from) return;
        }
      }
      for (int x = 0; x < n; ++x) {
        const bool x_at = t[x].next == kNoNode && (!t[x].done || !vanish);
        if (!x_at) continue;
        for (int y = x + 1; y < n; ++y) {
          const bool y_at = t[y].next == kNoNode && (!t[y].done || !vanish);
          if (y_at && t[x].node == t[y].node) return;
        }
      }
      for (int j = 0; j < n; ++j) {
        if (!t[j].done && t[j].next == kNoNode && t[j].node == task.goals[j]) t[j].done = 1;
      }
      const int nd = d + active;
      auto it = dist.find(t);
      if (it == dist.end() || nd < it->second) {
        dist[t] = nd;
        open.emplace(nd, t);
      }
    };
    rec(0);
  }
  return result;
}

}  // namespace skylane
