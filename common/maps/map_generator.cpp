#include "common/maps/map_generator.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <stdexcept>

#include "common/core/rng.h"

namespace skylane {
namespace {

struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int x) { return parent[x] == x ? x : parent[x] = Find(parent[x]); }
  bool Unite(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return false;
    parent[a] = b;
    return true;
  }
};

struct Candidate {
  double length;
  int u, v;
};

// Keeps a spanning tree of the candidates (shortest first), then adds each other candidate with
// probability keep.
void Build(Graph& g, std::vector<Candidate> cands, double keep, Rng& rng) {
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
    return std::tie(a.length, a.u, a.v) < std::tie(b.length, b.u, b.v);
  });
  DisjointSets sets(g.NumNodes());
  std::vector<char> used(cands.size(), 0);
  for (size_t i = 0; i < cands.size(); ++i) {
    if (sets.Unite(cands[i].u, cands[i].v)) {
      g.AddEdge(cands[i].u, cands[i].v, cands[i].length);
      used[i] = 1;
    }
  }
  for (size_t i = 0; i < cands.size(); ++i) {
    if (!used[i] && !g.Adjacent(cands[i].u, cands[i].v) && rng.UniformReal() < keep) {
      g.AddEdge(cands[i].u, cands[i].v, cands[i].length);
    }
  }
}

}  // namespace

MapKind ParseMapKind(const std::string& text) {
  if (text == "near-grid" || text == "grid") return MapKind::kNearGrid;
  if (text == "road") return MapKind::kRoad;
  throw std::invalid_argument("unknown map kind '" + text + "' (expected near-grid or road)");
}

Map GenerateMap(const GenerateOptions& o) {
  if (o.nodes < 2 || o.nodes > kMaxNodes) {
    throw std::invalid_argument("a map needs 2 to " + std::to_string(kMaxNodes) + " nodes, got " +
                                std::to_string(o.nodes));
  }
  auto check = [](const char* name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) {
      throw std::invalid_argument(std::string(name) + " must be in [" + std::to_string(lo) + ", " +
                                  std::to_string(hi) + "], got " + std::to_string(v));
    }
  };
  check("spacing", o.spacing, 1e-6, 1e6);
  check("step_length", o.step_length, 1e-6, 1e6);
  check("jitter", o.jitter, 0.0, 1.0);
  check("drop_fraction", o.drop_fraction, 0.0, 1.0);
  if (o.spacing / o.step_length > kMaxEdgeSteps / 10.0) {
    throw std::invalid_argument("spacing / step_length must be at most " +
                                std::to_string(kMaxEdgeSteps / 10) + " (edges of at most " +
                                std::to_string(kMaxEdgeSteps) + " steps), got " +
                                std::to_string(o.spacing / o.step_length));
  }
  Rng rng(MixSeed(o.seed, static_cast<uint64_t>(o.kind) * 1000003u + o.nodes));
  auto g = std::make_shared<Graph>(o.step_length);
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(o.nodes))));
  std::vector<Candidate> cands;
  auto dist = [&](int a, int b) {
    const Node &p = g->node(a), &q = g->node(b);
    return std::max(1e-6, std::hypot(p.x - q.x, p.y - q.y));
  };
  if (o.kind == MapKind::kNearGrid) {
    for (int i = 0; i < o.nodes; ++i) {
      Node n;
      n.x = (i % cols + o.jitter * (2 * rng.UniformReal() - 1)) * o.spacing;
      n.y = (i / cols + o.jitter * (2 * rng.UniformReal() - 1)) * o.spacing;
      g->AddNode(n);
    }
    for (int i = 0; i < o.nodes; ++i) {
      if (i % cols + 1 < cols && i + 1 < o.nodes) cands.push_back({dist(i, i + 1), i, i + 1});
      if (i + cols < o.nodes) cands.push_back({dist(i, i + cols), i, i + cols});
    }
    // Shuffle lengths' tie order a little so which edges drop is seeded, not geometric.
    for (auto& c : cands) c.length += 1e-9 * rng.UniformReal();
    Build(*g, cands, 1.0 - o.drop_fraction, rng);
  } else {
    // Road-like: scattered points, each linked to a few nearest ones; edge lengths vary a lot.
    const double side = cols * o.spacing;
    for (int i = 0; i < o.nodes; ++i) {
      Node n;
      n.x = side * rng.UniformReal();
      n.y = side * rng.UniformReal();
      g->AddNode(n);
    }
    // Nearest neighbours via a bucket grid (works for 10,000+ nodes).
    const int cells = std::max(1, cols / 2);
    const double cell = side / cells;
    std::vector<std::vector<int>> bucket(cells * cells);
    auto cell_of = [&](double v) {
      return std::min(cells - 1, std::max(0, static_cast<int>(v / cell)));
    };
    for (int i = 0; i < o.nodes; ++i)
      bucket[cell_of(g->node(i).y) * cells + cell_of(g->node(i).x)].push_back(i);
    constexpr int kNearest = 3;
    for (int i = 0; i < o.nodes; ++i) {
      std::vector<std::pair<double, int>> near;
      const int cx = cell_of(g->node(i).x), cy = cell_of(g->node(i).y);
      for (int r = 1; near.size() < kNearest + 1 && r <= cells; ++r) {
        near.clear();
        for (int y = std::max(0, cy - r); y <= std::min(cells - 1, cy + r); ++y) {
          for (int x = std::max(0, cx - r); x <= std::min(cells - 1, cx + r); ++x) {
            for (int j : bucket[y * cells + x]) {
              if (j != i) near.emplace_back(dist(i, j), j);
            }
          }
        }
      }
      std::sort(near.begin(), near.end());
      for (int k = 0; k < std::min<int>(kNearest, near.size()); ++k) {
        const int j = near[k].second;
        cands.push_back({near[k].first, std::min(i, j), std::max(i, j)});
      }
    }
    std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
      return std::tie(a.u, a.v) < std::tie(b.u, b.v);
    });
    cands.erase(std::unique(cands.begin(), cands.end(),
                            [](const Candidate& a, const Candidate& b) {
                              return a.u == b.u && a.v == b.v;
                            }),
                cands.end());
    Build(*g, cands, 0.6, rng);
    // A sparse candidate set may leave components: join them by their closest pairs.
    if (!g->IsConnected()) {
      DisjointSets sets(o.nodes);
      for (const Edge& e : g->edges()) sets.Unite(e.u, e.v);
      for (int i = 1; i < o.nodes; ++i) {
        if (sets.Find(i) != sets.Find(0)) {
          int best = -1;
          double bd = 1e300;
          for (int j = 0; j < o.nodes; ++j) {
            if (sets.Find(j) == sets.Find(0) && dist(i, j) < bd) {
              bd = dist(i, j);
              best = j;
            }
          }
          g->AddEdge(i, best, bd);
          sets.Unite(i, best);
        }
      }
    }
  }
  Map map;
  map.name = std::string(o.kind == MapKind::kNearGrid ? "near-grid" : "road") +
             std::to_string(o.nodes) + "-s" + std::to_string(o.seed);
  for (int i = 0; i < o.nodes; ++i) map.file_ids.push_back(std::to_string(i));
  map.metadata_json = nlohmann::json{
      {"generated_by", "skylane-map generate"},
      {"kind", o.kind == MapKind::kNearGrid ? "near-grid" : "road"},
      {"seed", o.seed}}.dump();
  map.graph = std::move(g);
  return map;
}

}  // namespace skylane
