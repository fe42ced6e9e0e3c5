// What a learner sees of one drone as a flat float array: compact features or the paper's τ.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "common/core/graph.h"
#include "common/core/world.h"
#include "common/features/encoder.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

enum class ObservationMode : uint8_t {
  // kFeaturesPerDrone floats per drone slot, the observing drone's slot first, then the other
  // drones in id order, padded with zero slots up to the widest world (see FeatureSlot).
  kFeatures,
  // The paper's τ (common/features/encoder.h), dense, for one map size: 5|V| + |V|^2 floats.
  kTau,
};
ObservationMode ParseObservationMode(const std::string& text);  // "features" | "tau"
const char* ToString(ObservationMode mode);

// One drone's slot of the compact features; every entry lies in [0, 1]. A drone that is not
// active (arrived, crashed, or a padding slot) is all zeros.
enum FeatureSlot : int {
  kFeatureActive = 0,  // 1
  kFeatureX = 1,       // position, interpolated along the edge it flies, scaled to the map's box
  kFeatureY = 2,
  kFeatureGoalX = 3,  // its goal, same scale
  kFeatureGoalY = 4,
  kFeatureDistance = 5,  // steps left to its goal on a shortest path / the map's distance scale
  kFeatureOnEdge = 6,    // 1 while on an edge
  kFeatureProgress = 7,  // progress / edge_steps on an edge, else 0
};
constexpr int kFeaturesPerDrone = 8;

// Writes observations for one map. Thread-safe once built (read-only).
class ObservationEncoder {
 public:
  // `max_drones` is the number of drone slots of kFeatures (at least the world's drone count).
  ObservationEncoder(std::shared_ptr<const Graph> graph, ObservationMode mode, int max_drones,
                     bool vanish_at_goal = true);

  ObservationMode mode() const { return mode_; }
  int size() const { return size_; }  // floats per drone observation
  int max_drones() const { return max_drones_; }
  const Graph& graph() const { return *graph_; }
  const std::shared_ptr<const ShortestPaths>& paths() const { return paths_; }

  // The observation of drone `self` among `drones`, into out[0, size()).
  void Write(std::span<const DroneState> drones, DroneId self, int step, float* out) const;
  // The observation of every drone among `drones`, drone d's at out + d * stride (the compact
  // features compute each drone's slot once).
  void WriteEvery(std::span<const DroneState> drones, int step, float* out, size_t stride) const;
  // Legal actions of `drone` as 0/1 over node ids into out[0, graph().NumNodes()).
  void WriteMask(const DroneState& drone, uint8_t* out) const;

 private:
  void WriteSlot(const DroneState& d, float* out) const;

  std::shared_ptr<const Graph> graph_;
  ObservationMode mode_;
  int max_drones_;
  int size_;
  std::shared_ptr<const ShortestPaths> paths_;
  std::unique_ptr<Encoder> tau_;
  double min_x_ = 0.0, min_y_ = 0.0, scale_x_ = 1.0, scale_y_ = 1.0;
  double distance_scale_ = 1.0;
};

}  // namespace skylane
