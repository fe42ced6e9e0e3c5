// Hand-made graphs for tests: nodes 0..n-1 on a line of x coordinates, edges with given costs.
#pragma once

#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "common/core/graph.h"

namespace skylane::testing_fixtures {

// step_length 1, so an edge of cost c takes ceil(c) steps.
inline std::shared_ptr<Graph> MakeGraph(int n,
                                        const std::vector<std::tuple<int, int, double>>& edges) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < n; ++i) g->AddNode(Node{std::to_string(i), double(i), 0});
  for (const auto& [u, v, c] : edges) g->AddEdge(u, v, c);
  return g;
}

}  // namespace skylane::testing_fixtures
