// The fleet rule's gridlock repair: drones that made no progress for a while are planned together
// in space-time (prioritised space-time A*), and the plan is flown for a window of steps.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/core/world.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

struct FleetRepairOptions {
  // A drone whose remaining steps have not fallen below their best for this many steps is stuck;
  // a stuck drone triggers a repair. Both thresholds are raised to 4 and 2 times the map's
  // longest edge (in steps) when those are larger.
  int stuck_steps = 64;
  // The repair plans every drone without progress for at least this many steps (the group).
  int group_steps = 32;
  int horizon = 96;  // steps planned and flown by one repair
  int restarts = 6;  // priority orders tried after the first when a drone finds no plan
  int64_t max_expansions = 4000;  // space-time states one drone's search may expand
  int retry_steps = 32;           // after a failed repair, steps before the next attempt
};

// How often repairs ran (summed over the episodes a FleetRepair saw).
struct FleetRepairStats {
  int64_t repairs = 0;  // plans made and flown
  int64_t failed = 0;   // plans attempted but not found (every order left a drone without one)
  int64_t aborted = 0;  // plans dropped in flight (a drone was not where its plan said)
  int64_t planned_drones = 0;
};

// Watches the observations of one episode, step by step (it needs every step a drone decides at;
// a step at which no drone is at a node may be skipped), and keeps the repair plan. The plan is a
// pure function of the observations seen, so copies fed the same observations agree.
//
// The group is planned against the other drones as obstacles where they stand (a drone flying
// toward a node holds that node), in priority order (fewer remaining steps first; a drone that
// finds no plan is moved to the front and the order retried): each drone's space-time A* (wait
// one step or fly a whole edge; vertex and head-on conflicts as the world has them) goes to its
// goal, or, when that is out of reach within the horizon, to the node nearest its goal where it
// can wait until the repair ends. While the plan is flown, the group's drones are pinned to it and
// no other drone may take a node the group still has to pass (FleetStep::Decide's pins), so the
// plan stays valid: the others only ever leave the nodes the plan avoided.
class FleetRepair {
 public:
  FleetRepair(std::shared_ptr<const ShortestPaths> paths, bool vanish_at_goal,
              FleetRepairOptions options = {});

  // Takes the observation of `step` (drones in the world's order). Returns true when a repair
  // plan is being flown at this step; then pinned()[i] is drone i's action (kNoNode: not in the
  // group; on an edge: its end) and blocked()[v] is 1 for the nodes the other drones may not take.
  bool Observe(int step, std::span<const DroneState> drones);
  std::span<const NodeId> pinned() const { return pinned_; }
  std::span<const char> blocked() const { return blocked_; }
  // The pinned actions could not be taken this step: drop the plan (the fleet rule decides).
  void Abort();
  void Reset();  // forget the episode
  const FleetRepairStats& stats() const { return stats_; }
  const FleetRepairOptions& options() const { return options_; }

 private:
  bool Plan(int step, std::span<const DroneState> drones, const std::vector<DroneId>& group);
  // Space-time A* of drone d from (start, t0) under the reservations so far; fills path_[d]
  // (positions at relative times 0..). False when no plan within the expansion limit.
  bool Search(DroneId d, const DroneState& s);
  void ReservePath(DroneId d);
  bool Free(NodeId v, int t, DroneId d) const;  // may drone d be AT v at relative time t
  bool FlightFree(NodeId from, NodeId to, int lo, int hi, DroneId d) const;
  void Pins(int step, std::span<const DroneState> drones);

  std::shared_ptr<const ShortestPaths> paths_;
  bool vanish_at_goal_ = true;
  FleetRepairOptions options_;
  FleetRepairStats stats_;

  // episode memory
  int last_step_ = -1;
  std::vector<NodeId> goals_, starts_;
  std::vector<int> best_remaining_, progress_step_;
  int retry_after_ = 0;

  // the plan being flown
  bool active_ = false;
  int plan_start_ = 0;
  int plan_end_ = 0;  // relative step at which the plan ends (its last move), <= horizon
  std::vector<char> in_group_;
  std::vector<std::vector<Position>> path_;  // per drone of the group: positions at 0..horizon
  std::vector<int> arrive_;                  // relative arrival time at the goal, or -1
  std::vector<NodeId> pinned_;
  std::vector<char> blocked_;

  // reservations (relative times 0..horizon)
  int width_ = 0;               // horizon + 1
  std::vector<int32_t> owner_;  // per (node, t): the drone AT it, or -1 (stamped)
  std::vector<uint32_t> owner_stamp_;
  std::vector<int> static_from_;  // per node: blocked for good from this time (stamped)
  std::vector<uint32_t> static_stamp_;
  struct Flight {
    NodeId from, to;
    int lo, hi;  // the steps of the flight
    DroneId owner;
  };
  std::vector<Flight> flights_;
  std::vector<std::vector<int>> flights_at_;  // per node: flights_ indices leaving or entering it
  std::vector<NodeId> flight_nodes_;          // nodes with a non-empty flights_at_
  uint32_t stamp_ = 0;
  // search scratch
  struct State {
    NodeId v;
    int t;
    int parent;
  };
  std::vector<State> states_;
  std::vector<uint32_t> seen_;  // per (node, t) == search stamp
  uint32_t search_stamp_ = 0;
};

}  // namespace skylane
