#include "common/paths/shortest_paths.h"

#include <algorithm>
#include <functional>
#include <queue>
#include <stdexcept>
#include <string>
#include <utility>

namespace skylane {
namespace {

// Up to this many steps per edge DijkstraSteps uses a ring of buckets instead of a heap.
constexpr int kDialMaxEdgeSteps = 4096;

}  // namespace

std::vector<int> DijkstraSteps(const Graph& graph, NodeId source) {
  std::vector<int> dist(graph.NumNodes(), kUnreachable);
  if (!graph.ValidNode(source)) {
    throw std::invalid_argument("DijkstraSteps: unknown source node " + std::to_string(source));
  }
  dist[source] = 0;
  int max_steps = 0;
  for (const Edge& e : graph.edges()) max_steps = std::max(max_steps, e.steps);
  if (max_steps <= kDialMaxEdgeSteps) {
    // Dial's buckets: a ring of max_steps + 1 buckets of nodes by tentative distance (same
    // distances as the heap, several times faster on short integer weights).
    std::vector<std::vector<NodeId>> ring(static_cast<size_t>(max_steps) + 1);
    ring[0].push_back(source);
    int64_t queued = 1;
    for (int d = 0; queued > 0; ++d) {
      std::vector<NodeId>& bucket = ring[d % ring.size()];
      // relaxing from distance d only fills other buckets (every edge has at least 1 step)
      for (size_t i = 0; i < bucket.size(); ++i) {
        const NodeId u = bucket[i];
        if (dist[u] != d) continue;
        for (const Neighbor& nb : graph.Neighbors(u)) {
          const int nd = d + nb.steps;
          if (nd < dist[nb.node]) {
            dist[nb.node] = nd;
            ring[nd % ring.size()].push_back(nb.node);
            ++queued;
          }
        }
      }
      queued -= static_cast<int64_t>(bucket.size());
      bucket.clear();
    }
    return dist;
  }
  using Item = std::pair<int, NodeId>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  queue.emplace(0, source);
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d != dist[u]) continue;
    for (const Neighbor& nb : graph.Neighbors(u)) {
      const int nd = d + nb.steps;
      if (nd < dist[nb.node]) {
        dist[nb.node] = nd;
        queue.emplace(nd, nb.node);
      }
    }
  }
  return dist;
}

ShortestPaths::ShortestPaths(std::shared_ptr<const Graph> graph, Method method)
    : graph_(std::move(graph)), method_(method) {
  if (!graph_) throw std::invalid_argument("ShortestPaths needs a graph");
  const int n = graph_->NumNodes();
  if (method_ == Method::kAuto) {
    method_ = n <= kFloydWarshallMaxNodes ? Method::kFloydWarshall : Method::kDijkstra;
  }
  if (method_ == Method::kFloydWarshall) {
    std::vector<int> d(static_cast<size_t>(n) * n, kUnreachable);
    for (int i = 0; i < n; ++i) d[static_cast<size_t>(i) * n + i] = 0;
    for (const Edge& e : graph_->edges()) {
      d[static_cast<size_t>(e.u) * n + e.v] =
          std::min(d[static_cast<size_t>(e.u) * n + e.v], e.steps);
      d[static_cast<size_t>(e.v) * n + e.u] =
          std::min(d[static_cast<size_t>(e.v) * n + e.u], e.steps);
    }
    for (int k = 0; k < n; ++k) {
      const int* dk = &d[static_cast<size_t>(k) * n];
      for (int i = 0; i < n; ++i) {
        int* di = &d[static_cast<size_t>(i) * n];
        const int dik = di[k];
        if (dik >= kUnreachable) continue;
        for (int j = 0; j < n; ++j) {
          const int via = dik + dk[j];
          if (via < di[j]) di[j] = via;
        }
      }
    }
    full_.assign(n, std::vector<int>(n));
    for (int to = 0; to < n; ++to) {
      for (int from = 0; from < n; ++from) {
        full_[to][from] = d[static_cast<size_t>(from) * n + to];
      }
    }
  } else {
    lazy_ = std::vector<std::atomic<const std::vector<int>*>>(n);
    for (auto& p : lazy_) p.store(nullptr, std::memory_order_relaxed);
    lazy_owned_.resize(n);
  }
}

ShortestPaths::~ShortestPaths() = default;

const std::vector<int>& ShortestPaths::Row(NodeId to) const {
  if (!graph_->ValidNode(to)) {
    throw std::out_of_range("ShortestPaths: unknown node " + std::to_string(to));
  }
  if (method_ == Method::kFloydWarshall) return full_[to];
  const std::vector<int>* row = lazy_[to].load(std::memory_order_acquire);
  if (row) return *row;
  std::lock_guard<std::mutex> lock(lazy_mutex_);
  row = lazy_[to].load(std::memory_order_acquire);
  if (row) return *row;
  lazy_owned_[to] = std::make_unique<std::vector<int>>(DijkstraSteps(*graph_, to));
  lazy_[to].store(lazy_owned_[to].get(), std::memory_order_release);
  return *lazy_owned_[to];
}

int ShortestPaths::Distance(NodeId from, NodeId to) const {
  if (!graph_->ValidNode(from)) {
    throw std::out_of_range("ShortestPaths: unknown node " + std::to_string(from));
  }
  return Row(to)[from];
}

std::span<const int> ShortestPaths::DistancesTo(NodeId to) const { return Row(to); }

NodeId ShortestPaths::NextHop(NodeId from, NodeId to) const {
  const std::vector<int>& row = Row(to);
  if (!graph_->ValidNode(from)) {
    throw std::out_of_range("ShortestPaths: unknown node " + std::to_string(from));
  }
  if (from == to || row[from] >= kUnreachable) return kNoNode;
  for (const Neighbor& nb : graph_->Neighbors(from)) {
    if (row[nb.node] < kUnreachable && nb.steps + row[nb.node] == row[from]) return nb.node;
  }
  return kNoNode;  // not reached on a consistent distance table
}

int DefaultMaxSteps(const ShortestPaths& paths) {
  const Graph& g = paths.graph();
  int bound = 0;
  if (paths.method() == ShortestPaths::Method::kFloydWarshall) {
    for (NodeId to = 0; to < g.NumNodes(); ++to) {
      for (int d : paths.DistancesTo(to)) {
        if (d < kUnreachable) bound = std::max(bound, d);
      }
    }
  } else if (g.NumNodes() > 0) {
    int ecc = 0;  // the diameter is at most twice the eccentricity of any node
    for (int d : paths.DistancesTo(0)) {
      if (d < kUnreachable) ecc = std::max(ecc, d);
    }
    bound = 2 * ecc;
  }
  // bound <= Graph::TotalSteps() <= kMaxGraphSteps, so 4 * bound fits an int64 (and an int).
  const int64_t limit = std::max<int64_t>(100, int64_t{4} * bound);
  return static_cast<int>(std::min<int64_t>(limit, kMaxEpisodeSteps));
}

}  // namespace skylane
