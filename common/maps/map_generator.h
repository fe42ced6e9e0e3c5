// Seeded random maps for tests and scale runs: near-grid (like near-grid9/20) and road-like.
#pragma once

#include <cstdint>
#include <string>

#include "common/maps/map.h"

namespace skylane {

enum class MapKind : uint8_t { kNearGrid, kRoad };
MapKind ParseMapKind(const std::string& text);  // "near-grid" | "road"

struct GenerateOptions {
  MapKind kind = MapKind::kNearGrid;
  int nodes = 9;
  uint64_t seed = 1;
  double spacing = 20.0;  // mean distance between neighbouring nodes
  double step_length = 5.0;
  double jitter = 0.25;        // near-grid: coordinate noise as a fraction of spacing
  double drop_fraction = 0.1;  // near-grid: share of grid edges removed (connectivity kept)
};

// Always connected. Node ids 0..nodes-1. Throws std::invalid_argument for nodes < 2.
Map GenerateMap(const GenerateOptions& options);

}  // namespace skylane
