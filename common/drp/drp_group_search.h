// The exact optimum of a small group of drones under DRP rules: A* over the joint places.
#pragma once

#include <cstdint>
#include <vector>

#include "common/core/types.h"
#include "common/drp/drp_episode.h"
#include "common/drp/drp_space_time.h"

namespace skylane {

struct DrpGroupOptions {
  int time_limit = DrpConfig{}.time_limit;  // the episode's step limit
  int64_t max_labels = 4'000'000;  // stop (with a proven lower bound) after this many labels
  double cpu_seconds = 0;          // > 0: and after this much CPU time of the calling thread
  // > 0: a cost known to be reachable; only cheaper plans are sought. When there is none, the
  // result is proven with lower_bound = upper_bound and no tracks.
  int upper_bound = 0;
};

struct DrpGroupResult {
  // lower_bound is the optimum. tracks then hold an optimal plan, unless the search proved that
  // nothing is cheaper than options.upper_bound (then tracks is empty).
  bool proven = false;
  int lower_bound = 0;  // a proven lower bound on the group's optimal cost (the optimum if proven)
  std::vector<DrpTrack> tracks;
  int64_t labels = 0;    // search labels created
  int64_t expanded = 0;  // labels expanded
};

// The search over the joint places of up to kMaxDrones drones: a label is every drone's place
// after step t (a drone on its goal is pinned there and has arrived), the sum of the arrival
// steps so far (A) and t; its cost so far is A + t per drone not yet arrived, and the remaining
// cost of a drone is at least min(its fewest steps to its goal, time_limit - t) (consistent).
// Successors: every drone not arrived waits (at a node or mid-edge) or moves one step; any two
// drones whose places after the step collide (the DRP distance rule) are refused. A label is
// dropped when another of the same places has t and A no larger (it can wait in place to reach
// it, nobody moving, at no larger cost; whatever the later one does next, the earlier one can do
// sooner), so a label also stands for "everybody waits from here to the time limit", an end of
// cost A + (drones not arrived) x time_limit. The first end reached in order of cost (every drone
// arrived, the time limit, or such a wait) is optimal: the challenge's cost, the time limit for
// a drone that never arrives. A drone whose start is its goal is pinned from step 0 and costs the
// time limit (it never earns its arrival). Deterministic: the order depends on the inputs alone.
class DrpGroupSearch {
 public:
  // At most 6, and only as many as fit 64 bits of place ids (6 on 548 places, 5 on 1,028).
  static constexpr int kMaxDrones = 6;
  explicit DrpGroupSearch(const DrpPlaces& places);

  const DrpPlaces& places() const { return places_; }
  bool Collide(int p, int q) const {
    const size_t i = static_cast<size_t>(p) * np_ + q;
    return (collide_[i >> 6] >> (i & 63)) & 1;
  }
  DrpGroupResult Solve(const std::vector<NodeId>& starts, const std::vector<NodeId>& goals,
                       const DrpGroupOptions& options = {}) const;

 private:
  const DrpPlaces& places_;
  size_t np_;
  std::vector<uint64_t> collide_;  // np x np bits: the places closer than the collision distance
};

}  // namespace skylane
