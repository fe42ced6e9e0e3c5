#include "common/core/graph.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace skylane {

namespace {

std::string Number(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

}  // namespace

int StepsFor(double cost, double step_length) {
  if (!std::isfinite(cost) || !(cost > 0.0)) {
    throw std::invalid_argument("cost must be finite and > 0, got " + Number(cost));
  }
  if (!std::isfinite(step_length) || !(step_length > 0.0)) {
    throw std::invalid_argument("step_length must be a finite number > 0, got " +
                                Number(step_length));
  }
  const double ratio = cost / step_length;
  const double k = std::ceil(ratio - 1e-9 * std::max(1.0, ratio));
  // Compared as a double before any conversion: 1e300 or 4.67e9 must not reach the int cast.
  if (!(k <= static_cast<double>(kMaxEdgeSteps))) {
    throw std::invalid_argument("cost " + Number(cost) + " at step_length " + Number(step_length) +
                                " takes " + Number(k) + " steps, more than the limit of " +
                                std::to_string(kMaxEdgeSteps) + " steps per edge");
  }
  return std::max(1, static_cast<int>(k));
}

Graph::Graph(double step_length) : step_length_(step_length) {
  if (!(step_length > 0.0) || !std::isfinite(step_length)) {
    throw std::invalid_argument("step_length must be a finite number > 0, got " +
                                std::to_string(step_length));
  }
}

NodeId Graph::AddNode(Node node) {
  if (NumNodes() >= kMaxNodes) {
    throw std::invalid_argument("too many nodes: the limit is " + std::to_string(kMaxNodes));
  }
  if (!std::isfinite(node.x) || !std::isfinite(node.y)) {
    throw std::invalid_argument("node coordinates must be finite, got (" + Number(node.x) + ", " +
                                Number(node.y) + ")");
  }
  nodes_.push_back(std::move(node));
  adjacency_.emplace_back();
  return NumNodes() - 1;
}

EdgeId Graph::AddEdge(NodeId u, NodeId v, double cost) {
  const std::string what = "edge " + std::to_string(u) + "-" + std::to_string(v);
  if (!ValidNode(u) || !ValidNode(v)) throw std::invalid_argument(what + ": unknown node");
  if (u == v) throw std::invalid_argument(what + ": self loop");
  if (FindEdge(u, v) != kNoEdge) throw std::invalid_argument(what + ": duplicate edge");
  int k = 0;
  try {
    k = StepsFor(cost, step_length_);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(what + ": " + e.what());
  }
  if (total_steps_ + k > kMaxGraphSteps) {
    throw std::invalid_argument(what + ": the edges' steps add up to more than the limit of " +
                                std::to_string(kMaxGraphSteps) + " per graph");
  }
  total_steps_ += k;
  const EdgeId id = NumEdges();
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
  std::vector<int> steps(edges_.size());
  int64_t total = 0;
  for (size_t i = 0; i < edges_.size(); ++i) {
    const Edge& e = edges_[i];
    try {
      steps[i] = StepsFor(e.cost, step_length);
    } catch (const std::invalid_argument& x) {
      throw std::invalid_argument("edge " + std::to_string(e.u) + "-" + std::to_string(e.v) + ": " +
                                  x.what());
    }
    total += steps[i];
    if (total > kMaxGraphSteps) {
      throw std::invalid_argument("at step_length " + Number(step_length) +
                                  " the edges' steps add up to more than the limit of " +
                                  std::to_string(kMaxGraphSteps) + " per graph");
    }
  }
  step_length_ = step_length;
  total_steps_ = total;
  for (size_t i = 0; i < edges_.size(); ++i) edges_[i].steps = steps[i];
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
