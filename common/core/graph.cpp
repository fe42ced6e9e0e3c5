#include "common/core/graph.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace skylane {

int StepsFor(double cost, double step_length) {
  const double ratio = cost / step_length;
  const double k = std::ceil(ratio - 1e-9 * std::max(1.0, ratio));
  return std::max(1, static_cast<int>(k));
}

Graph::Graph(double step_length) : step_length_(step_length) {
  if (!(step_length > 0.0) || !std::isfinite(step_length)) {
    throw std::invalid_argument("step_length must be a finite number > 0, got " +
                                std::to_string(step_length));
  }
}

NodeId Graph::AddNode(Node node) {
  nodes_.push_back(std::move(node));
  adjacency_.emplace_back();
  return NumNodes() - 1;
}

EdgeId Graph::AddEdge(NodeId u, NodeId v, double cost) {
  const std::string what = "edge " + std::to_string(u) + "-" + std::to_string(v);
  if (!ValidNode(u) || !ValidNode(v)) throw std::invalid_argument(what + ": unknown node");
  if (u == v) throw std::invalid_argument(what + ": self loop");
  if (!std::isfinite(cost) || cost <= 0.0) {
    throw std::invalid_argument(what + ": cost must be finite and > 0, got " +
                                std::to_string(cost));
  }
  if (FindEdge(u, v) != kNoEdge) throw std::invalid_argument(what + ": duplicate edge");
  const EdgeId id = NumEdges();
  const int k = StepsFor(cost, step_length_);
  edges_.push_back(Edge{u, v, cost, k});
  auto insert = [&](NodeId a, NodeId b) {
    auto& list = adjacency_[a];
    Neighbor nb{b, id, k};
    list.insert(
        std::lower_bound(list.begin(), list.end(), nb,
                         [](const Neighbor& x, const Neighbor& y) { return x.node < y.node; }),
        nb);
  };
  insert(u, v);
  insert(v, u);
  return id;
}

EdgeId Graph::FindEdge(NodeId u, NodeId v) const {
  if (!ValidNode(u) || !ValidNode(v)) return kNoEdge;
  const auto& list = adjacency_[u];
  auto it = std::lower_bound(list.begin(), list.end(), v,
                             [](const Neighbor& x, NodeId n) { return x.node < n; });
  return (it != list.end() && it->node == v) ? it->edge : kNoEdge;
}

int Graph::Steps(NodeId u, NodeId v) const {
  const EdgeId e = FindEdge(u, v);
  if (e == kNoEdge) {
    throw std::invalid_argument("nodes " + std::to_string(u) + " and " + std::to_string(v) +
                                " are not adjacent");
  }
  return edges_[e].steps;
}

void Graph::SetStepLength(double step_length) {
  if (!(step_length > 0.0) || !std::isfinite(step_length)) {
    throw std::invalid_argument("step_length must be a finite number > 0, got " +
                                std::to_string(step_length));
  }
  step_length_ = step_length;
  for (auto& e : edges_) e.steps = StepsFor(e.cost, step_length_);
  for (auto& list : adjacency_) {
    for (auto& nb : list) nb.steps = edges_[nb.edge].steps;
  }
}

bool Graph::IsConnected() const {
  if (nodes_.empty()) return true;
  std::vector<char> seen(nodes_.size(), 0);
  std::vector<NodeId> stack{0};
  seen[0] = 1;
  int count = 1;
  while (!stack.empty()) {
    const NodeId u = stack.back();
    stack.pop_back();
    for (const auto& nb : adjacency_[u]) {
      if (!seen[nb.node]) {
        seen[nb.node] = 1;
        ++count;
        stack.push_back(nb.node);
      }
    }
  }
  return count == NumNodes();
}

int Graph::MaxDegree() const {
  int d = 0;
  for (const auto& list : adjacency_) d = std::max(d, static_cast<int>(list.size()));
  return d;
}

}  // namespace skylane
