// The learning drone's input under DRP rules: τ's blocks, with every drone placed by its DRP point
// (a mid-edge drone on its edge with the fraction it has flown) and drones pinned at their goal
// kept on the map (docs/DRP.md, "MARL-SA under DRP rules").
#pragma once

#include <map>
#include <memory>

#include "common/core/world.h"
#include "common/drp/drp_episode.h"
#include "common/features/encoder.h"

namespace skylane {

// τ under DRP rules ("drp-tau-v1"): the layout, coll(V), tasks, hint and action mask of Encoder
// (common/features/encoder.h), read from the world's DroneState mirror, except the positions:
//   - a drone AT node u (its point is u's, as DRP's available actions decide): 1 at u;
//   - a drone on the edge s -> t: 1 - f at s and f at t, f = |point - s| / |t - s| (the share
//     of the edge flown, clamped to [0, 1]); skylane's τ reads steps flown, which a DRP world's
//     mirror does not carry, so it would put the drone at s;
//   - a drone that reached its goal stays there (pinned, it still collides): placed at its goal
//     in the self, others and per-drone blocks (it has left the tasks matrix).
// The encoder reads the DRP episode of one world: Encode throws std::logic_error for an
// observation that does not view that world's drones.
class DrpEncoder final : public Encoder {
 public:
  // `world` (not owned, outlives the encoder) must run DRP rules; `search` is built on its map.
  // Throws std::invalid_argument otherwise.
  DrpEncoder(std::shared_ptr<const SearchPolicy> search, ActionMask mask, bool search_hint,
             int drone_blocks, const World* world);

  const char* name() const override { return "drp-tau-v1"; }
  RuleSetKind rules() const override { return RuleSetKind::kDrp; }
  const World& world() const { return *world_; }

  // The share of its edge drone i has flown (0 when AT a node).
  static double Fraction(const DrpEpisode& episode, DroneId i);

 protected:
  void AddPosition(const Observation& obs, DroneId j, int offset,
                   std::map<int, double>* acc) const override;
  bool OnMap(const DroneState& d) const override { return d.status != DroneStatus::kCrashed; }

 private:
  const World* world_;
};

}  // namespace skylane
