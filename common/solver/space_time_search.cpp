#include "common/solver/space_time_search.h"

#include <algorithm>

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

}  // namespace skylane::cbs
