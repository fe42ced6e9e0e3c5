// Undirected weighted graph with dense node ids; each edge knows how many steps it takes to fly.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/types.h"

namespace skylane {

constexpr double kDefaultStepLength = 1.0;

// The documented limits every map is checked against before any number is converted:
// an edge takes at most kMaxEdgeSteps steps, the steps of all edges of a graph add up to at most
// kMaxGraphSteps (so every path length, and 4 times it, fits an int), a graph has at most
// kMaxNodes nodes, and an episode lasts at most kMaxEpisodeSteps steps.
constexpr int kMaxEdgeSteps = 100'000;
constexpr int64_t kMaxGraphSteps = 100'000'000;
constexpr int kMaxNodes = 1'000'000;
constexpr int kMaxEpisodeSteps = 10'000'000;

// k(e) = max(1, ceil(cost / step_length)), with a tolerance so that 10/5 is 2, not 3. Throws
// std::invalid_argument (naming the cost, the step length and the limit) unless cost and
// step_length are finite and > 0 and k <= kMaxEdgeSteps.
int StepsFor(double cost, double step_length);

struct Node {
  std::string name;  // optional display name (the id it had in its file)
  double x = 0.0;
  double y = 0.0;
};

struct Edge {
  NodeId u = kNoNode;
  NodeId v = kNoNode;
  double cost = 0.0;
  int steps = 1;  // k(e)
};

struct Neighbor {
  NodeId node = kNoNode;
  EdgeId edge = kNoEdge;
  int steps = 1;
};

class Graph {
 public:
  explicit Graph(double step_length = kDefaultStepLength);

  // Throws std::invalid_argument beyond kMaxNodes nodes or on a non-finite coordinate.
  NodeId AddNode(Node node);
  // Throws std::invalid_argument on unknown ids, self loops, duplicates, non-finite or <= 0 cost,
  // more than kMaxEdgeSteps steps, or a total beyond kMaxGraphSteps.
  EdgeId AddEdge(NodeId u, NodeId v, double cost);

  int NumNodes() const { return static_cast<int>(nodes_.size()); }
  int NumEdges() const { return static_cast<int>(edges_.size()); }
  bool ValidNode(NodeId n) const { return n >= 0 && n < NumNodes(); }
  const Node& node(NodeId n) const { return nodes_[n]; }
  const Edge& edge(EdgeId e) const { return edges_[e]; }
  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<Edge>& edges() const { return edges_; }
  // Neighbours of u sorted by node id.
  const std::vector<Neighbor>& Neighbors(NodeId u) const { return adjacency_[u]; }
  EdgeId FindEdge(NodeId u, NodeId v) const;  // kNoEdge when not adjacent
  bool Adjacent(NodeId u, NodeId v) const { return FindEdge(u, v) != kNoEdge; }
  int Steps(NodeId u, NodeId v) const;  // k of edge u-v; throws when not adjacent

  double step_length() const { return step_length_; }
  // Recomputes every edge's steps; throws (leaving the graph unchanged) when an edge or the
  // total would exceed its limit.
  void SetStepLength(double step_length);
  int64_t TotalSteps() const { return total_steps_; }  // sum of every edge's k
  bool IsConnected() const;
  int MaxDegree() const;

 private:
  double step_length_;
  int64_t total_steps_ = 0;
  std::vector<Node> nodes_;
  std::vector<Edge> edges_;
  std::vector<std::vector<Neighbor>> adjacency_;
};

}  // namespace skylane
