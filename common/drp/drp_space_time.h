// Space-time search for one drone under DRP rules: its places, which lie within the collision
// distance, and A*.
#pragma once

#include <cstdint>
#include <vector>

#include "common/core/types.h"
#include "common/drp/drp_planner.h"

namespace skylane {

// Every place a drone can be after a whole step under DRP rules: a node (place id = node id), or
// the m-th point of a flight u -> v (1 <= m < its steps); a drone may wait at either (mid-edge by
// an unavailable action). Near(p) lists the places closer than the collision distance (the
// speed) to p, p included: two drones at such places after a step collide.
class DrpPlaces {
 public:
  explicit DrpPlaces(const DrpFlights& flights);

  const DrpFlights& flights() const { return f_; }
  int size() const { return static_cast<int>(point_.size()); }
  const DrpPoint& point(int p) const { return point_[p]; }
  NodeId node(int p) const { return node_[p]; }  // kNoNode in the middle of a flight
  NodeId from(int p) const { return from_[p]; }
  NodeId toward(int p) const { return toward_[p]; }
  int next(int p) const { return next_[p]; }                           // mid-flight: one step on
  const std::vector<int>& first(NodeId u) const { return first_[u]; }  // a node: one step out
  const std::vector<int>& Near(int p) const { return near_[p]; }
  // Fewest steps from place p to the goal; -1 when unreachable.
  int Remaining(int p, NodeId goal) const;
  // The DRP action that takes a drone from place p to place q one step later (q == p: a wait).
  NodeId Action(int p, int q) const;

 private:
  int Add(DrpPoint pt, NodeId node, NodeId from, NodeId toward, int left);
  const DrpFlights& f_;
  std::vector<DrpPoint> point_;
  std::vector<NodeId> node_, from_, toward_;
  std::vector<int> left_, next_;
  std::vector<std::vector<int>> first_, near_;
};

// One drone's plan: its place after every step 0..horizon (pinned at its goal from its arrival
// on) and its arrival step (0: it never arrives).
struct DrpTrack {
  std::vector<int> places;
  int arrival = 0;
};

// For every (place, step), how many planned drones (or marked constraints) it would collide with.
class DrpOccupancy {
 public:
  DrpOccupancy(const DrpPlaces& places, int horizon);
  int horizon() const { return horizon_; }
  void Add(const DrpTrack& track) { Apply(track, +1); }
  void Remove(const DrpTrack& track) { Apply(track, -1); }
  // Marks the single entry (p, t) (a constraint: the drone may not be at p after step t).
  void Mark(int p, int t, int delta = 1) { count_[Index(p, t)] += delta; }
  int Count(int p, int t) const { return count_[Index(p, t)]; }
  void Clear();

 private:
  size_t Index(int p, int t) const { return static_cast<size_t>(t) * np_ + p; }
  void Apply(const DrpTrack& track, int delta);
  const DrpPlaces& places_;
  int horizon_;
  size_t np_;
  std::vector<int32_t> count_;
};

// Reusable memory of PlanDrone (one per thread).
struct DrpSearchSpace {
  std::vector<int32_t> parent, conflicts;
  std::vector<uint32_t> stamp;
  uint32_t generation = 0;
};

// Space-time A* for one drone from `start` (step 0) to `goal`: the earliest arrival such that no
// (place, step) on the way, nor the goal from the arrival to the horizon, has a nonzero count in
// `hard` (may be null); among the earliest, the fewest collisions counted by `soft` (may be
// null). Without an arrival by the horizon and with `survive`, the plan clear of `hard` to the
// horizon ending nearest the goal (arrival 0). False when there is neither.
bool PlanDrone(const DrpPlaces& places, NodeId start, NodeId goal, int horizon,
               const DrpOccupancy* hard, const DrpOccupancy* soft, bool survive,
               DrpSearchSpace* space, DrpTrack* out);

// The joint actions (a node id per drone per step) that fly the tracks, up to `steps` steps.
std::vector<std::vector<NodeId>> DrpActions(const DrpPlaces& places,
                                            const std::vector<DrpTrack>& tracks, int steps);

// The first collision between two tracks: (step, drone a, drone b), or step -1 when none.
struct DrpTrackConflict {
  int step = -1;
  int a = -1, b = -1;
};
DrpTrackConflict FirstConflict(const DrpPlaces& places, const std::vector<DrpTrack>& tracks,
                               int last_step);

}  // namespace skylane
