// Shared helpers of the skylane benchmarks: cached generated maps and task streams.
#pragma once

#include <map>
#include <memory>
#include <utility>

#include "common/maps/map_generator.h"

namespace skylane::bench {

constexpr uint64_t kMapSeed = 7;
constexpr uint64_t kTaskSeed = 11;

// kind 0 = near-grid, 1 = road. Maps are generated once per process (10,000 nodes take a while).
inline std::shared_ptr<const Graph> BenchGraph(int nodes, int kind) {
  static std::map<std::pair<int, int>, std::shared_ptr<const Graph>> cache;
  auto& slot = cache[{nodes, kind}];
  if (!slot) {
    GenerateOptions o;
    o.kind = kind == 0 ? MapKind::kNearGrid : MapKind::kRoad;
    o.nodes = nodes;
    o.seed = kMapSeed;
    slot = GenerateMap(o).graph;
  }
  return slot;
}

inline const char* KindName(int kind) { return kind == 0 ? "near-grid" : "road"; }

}  // namespace skylane::bench
