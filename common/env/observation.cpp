#include "common/env/observation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "common/core/rules.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane {

ObservationMode ParseObservationMode(const std::string& text) {
  if (text == "features") return ObservationMode::kFeatures;
  if (text == "tau") return ObservationMode::kTau;
  throw std::invalid_argument("observation mode: unknown value '" + text +
                              "' (expected features or tau)");
}

const char* ToString(ObservationMode mode) {
  return mode == ObservationMode::kTau ? "tau" : "features";
}

ObservationEncoder::ObservationEncoder(std::shared_ptr<const Graph> graph, ObservationMode mode,
                                       int max_drones, bool vanish_at_goal)
    : graph_(std::move(graph)), mode_(mode), max_drones_(max_drones) {
  if (!graph_) throw std::invalid_argument("ObservationEncoder: null graph");
  if (max_drones_ < 1) {
    throw std::invalid_argument("ObservationEncoder: max_drones " + std::to_string(max_drones_) +
                                " < 1");
  }
  paths_ = std::make_shared<ShortestPaths>(graph_);
  if (mode_ == ObservationMode::kTau) {
    SearchConfig config;
    config.vanish_at_goal = vanish_at_goal;
    tau_ = std::make_unique<Encoder>(std::make_shared<SearchPolicy>(paths_, config),
                                     ActionMask::kNeighbors);
    size_ = tau_->size();
  } else {
    size_ = kFeaturesPerDrone * max_drones_;
  }
  // The map's bounding box and distance scale (the longest shortest path plus the longest edge,
  // so a drone in mid-edge stays within 1).
  const auto& nodes = graph_->nodes();
  if (!nodes.empty()) {
    double max_x = nodes[0].x, max_y = nodes[0].y;
    min_x_ = nodes[0].x;
    min_y_ = nodes[0].y;
    for (const Node& n : nodes) {
      min_x_ = std::min(min_x_, n.x);
      min_y_ = std::min(min_y_, n.y);
      max_x = std::max(max_x, n.x);
      max_y = std::max(max_y, n.y);
    }
    scale_x_ = max_x > min_x_ ? 1.0 / (max_x - min_x_) : 0.0;
    scale_y_ = max_y > min_y_ ? 1.0 / (max_y - min_y_) : 0.0;
  }
  int longest = 1, longest_edge = 1;
  for (NodeId v = 0; v < graph_->NumNodes(); ++v) {
    for (int d : paths_->DistancesTo(v)) {
      if (d < kUnreachable) longest = std::max(longest, d);
    }
  }
  for (const Edge& e : graph_->edges()) longest_edge = std::max(longest_edge, e.steps);
  distance_scale_ = 1.0 / (longest + longest_edge);
}

void ObservationEncoder::WriteSlot(const DroneState& d, float* out) const {
  std::fill(out, out + kFeaturesPerDrone, 0.0f);
  if (!d.Active()) return;
  const Node& a = graph_->node(d.pos.node);
  double x = a.x, y = a.y, f = 0.0;
  int left = 0;
  if (d.pos.OnEdge()) {
    const Node& b = graph_->node(d.pos.next);
    f = static_cast<double>(d.pos.progress) / std::max(1, d.pos.edge_steps);
    x += f * (b.x - a.x);
    y += f * (b.y - a.y);
    left = d.pos.edge_steps - d.pos.progress + paths_->Distance(d.pos.next, d.goal);
  } else {
    left = paths_->Distance(d.pos.node, d.goal);
  }
  const Node& g = graph_->node(d.goal);
  out[kFeatureActive] = 1.0f;
  out[kFeatureX] = static_cast<float>((x - min_x_) * scale_x_);
  out[kFeatureY] = static_cast<float>((y - min_y_) * scale_y_);
  out[kFeatureGoalX] = static_cast<float>((g.x - min_x_) * scale_x_);
  out[kFeatureGoalY] = static_cast<float>((g.y - min_y_) * scale_y_);
  out[kFeatureDistance] =
      left >= kUnreachable ? 1.0f : static_cast<float>(std::min(1.0, left * distance_scale_));
  out[kFeatureOnEdge] = d.pos.OnEdge() ? 1.0f : 0.0f;
  out[kFeatureProgress] = static_cast<float>(f);
}

void ObservationEncoder::Write(std::span<const DroneState> drones, DroneId self, int step,
                               float* out) const {
  const int n = static_cast<int>(drones.size());
  if (mode_ == ObservationMode::kTau) {
    std::fill(out, out + size_, 0.0f);
    if (!drones[self].Active()) return;
    SparseVector tau;
    tau_->Encode(Observation{self, step, drones}, &tau, nullptr);
    for (size_t i = 0; i < tau.index.size(); ++i) out[tau.index[i]] = tau.value[i];
    return;
  }
  if (n > max_drones_) {
    throw std::invalid_argument("ObservationEncoder: " + std::to_string(n) + " drones > " +
                                std::to_string(max_drones_) + " slots");
  }
  WriteSlot(drones[self], out);
  int slot = 1;
  for (int j = 0; j < n; ++j) {
    if (j != self) WriteSlot(drones[j], out + kFeaturesPerDrone * slot++);
  }
  std::fill(out + kFeaturesPerDrone * slot, out + size_, 0.0f);
}

void ObservationEncoder::WriteEvery(std::span<const DroneState> drones, int step, float* out,
                                    size_t stride) const {
  const int n = static_cast<int>(drones.size());
  if (mode_ == ObservationMode::kTau) {
    for (int d = 0; d < n; ++d) Write(drones, d, step, out + d * stride);
    return;
  }
  if (n > max_drones_) {
    throw std::invalid_argument("ObservationEncoder: " + std::to_string(n) + " drones > " +
                                std::to_string(max_drones_) + " slots");
  }
  // Drone d's observation: its own slot, then the others' in id order, then zero padding.
  float slots[kFeaturesPerDrone * 64];
  std::vector<float> heap;
  float* s = slots;
  if (n > 64) {
    heap.resize(static_cast<size_t>(n) * kFeaturesPerDrone);
    s = heap.data();
  }
  for (int j = 0; j < n; ++j) WriteSlot(drones[j], s + j * kFeaturesPerDrone);
  constexpr size_t kSlotBytes = kFeaturesPerDrone * sizeof(float);
  for (int d = 0; d < n; ++d) {
    float* o = out + d * stride;
    std::memcpy(o, s + d * kFeaturesPerDrone, kSlotBytes);
    if (d > 0) std::memcpy(o + kFeaturesPerDrone, s, d * kSlotBytes);
    if (d + 1 < n) {
      std::memcpy(o + (d + 1) * kFeaturesPerDrone, s + (d + 1) * kFeaturesPerDrone,
                  (n - d - 1) * kSlotBytes);
    }
    std::fill(o + n * kFeaturesPerDrone, o + size_, 0.0f);
  }
}

void ObservationEncoder::WriteMask(const DroneState& drone, uint8_t* out) const {
  std::memset(out, 0, graph_->NumNodes());
  thread_local std::vector<NodeId> legal;
  LegalActions(*graph_, drone, &legal);
  for (NodeId a : legal) out[a] = 1;
}

}  // namespace skylane
