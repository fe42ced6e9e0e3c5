// Test fixture: a DRP path graph through the given points (step length 5, the DRP speed; each
// edge as long as the distance between its ends).
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "common/core/graph.h"
#include "common/drp/drp_episode.h"

namespace skylane {

inline std::shared_ptr<const Graph> Line(std::vector<std::pair<double, double>> points) {
  auto g = std::make_shared<Graph>(DrpConfig{}.speed);
  for (auto [x, y] : points) g->AddNode(Node{"", x, y});
  for (int i = 0; i + 1 < g->NumNodes(); ++i) {
    const Node &a = g->node(i), &b = g->node(i + 1);
    g->AddEdge(i, i + 1, DrpDistance(a.x, a.y, b.x, b.y));
  }
  return g;
}

}  // namespace skylane
