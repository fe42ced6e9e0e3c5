// All-pairs shortest step distances d(u,v) on k(e) weights: Floyd–Warshall or per-goal Dijkstra.
#pragma once

#include <atomic>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "common/core/graph.h"
#include "common/core/types.h"

namespace skylane {

// Distance when no path exists. Small enough that kUnreachable + kUnreachable does not overflow.
constexpr int kUnreachable = std::numeric_limits<int>::max() / 4;

// Up to this many nodes kAuto uses Floyd–Warshall (O(|V|^3) once, then O(1) look-ups); above it,
// one Dijkstra per goal, computed lazily the first time that goal is asked for.
constexpr int kFloydWarshallMaxNodes = 256;

class ShortestPaths {
 public:
  enum class Method { kAuto, kFloydWarshall, kDijkstra };

  explicit ShortestPaths(std::shared_ptr<const Graph> graph, Method method = Method::kAuto);
  ~ShortestPaths();
  ShortestPaths(const ShortestPaths&) = delete;
  ShortestPaths& operator=(const ShortestPaths&) = delete;

  // Steps of a shortest path from `from` to `to`; kUnreachable when there is none.
  int Distance(NodeId from, NodeId to) const;
  // Lowest-id neighbour of `from` on a shortest path to `to`; kNoNode when from == to or
  // unreachable.
  NodeId NextHop(NodeId from, NodeId to) const;
  // d(v, to) for every v (the graph is undirected, so also d(to, v)). Thread-safe.
  std::span<const int> DistancesTo(NodeId to) const;

  const Graph& graph() const { return *graph_; }
  const std::shared_ptr<const Graph>& graph_ptr() const { return graph_; }
  Method method() const { return method_; }  // kFloydWarshall or kDijkstra, never kAuto

 private:
  const std::vector<int>& Row(NodeId to) const;

  std::shared_ptr<const Graph> graph_;
  Method method_;
  std::vector<std::vector<int>> full_;  // Floyd–Warshall: full_[to][from]
  // Dijkstra: rows computed on demand, published through atomics (readers never lock).
  mutable std::vector<std::atomic<const std::vector<int>*>> lazy_;
  mutable std::mutex lazy_mutex_;
  mutable std::vector<std::unique_ptr<std::vector<int>>> lazy_owned_;
};

// Single-source Dijkstra on step weights (the reference the tests compare Floyd–Warshall with).
std::vector<int> DijkstraSteps(const Graph& graph, NodeId source);

// A generous episode limit for this map: 4 × (diameter bound), at least 100 steps, at most
// kMaxEpisodeSteps.
int DefaultMaxSteps(const ShortestPaths& paths);

}  // namespace skylane
