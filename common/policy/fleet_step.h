// The fleet search rule's joint decision: priority inheritance with backtracking (PIBT) on
// multi-step edges.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/core/world.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

// Decides every drone's action for one step from the common observation, in time near-linear in
// the drones (docs/SEARCH.md, "The fleet rule"). Drones AT nodes decide in priority order (fewer
// remaining steps first, then lower id); each takes its best candidate (k(u,v) + d(v,g); waiting
// 1 + d(u,g); free nodes before occupied ones on ties) that no drone is flying toward, that no
// higher-priority drone claimed, and that is not a head-on move. When the candidate is held by a
// drone that has not decided yet, that drone inherits the priority and must move away first
// (recursively); if it cannot, the next candidate is tried. A drone that finds nothing waits.
// A standoff (two drones each on the other's shortest path, facing each other) is settled first
// by escape cost, as in the improved rule: the drone that reaches a node off the other's shortest
// paths in fewer steps steps aside along that route and the other follows, whatever their
// priorities (so a drone in a dead end is never pushed back into it). When neither can step
// aside and the other cannot be pushed back, the stronger one retreats, pushing the drones behind
// it, so the other comes out (a failed attempt is undone through a log). Dead ends (a tree side
// of a bridge) are settled by the graph, not by escape costs: a drone inside that must come
// out has the right of way, the drone at the mouth makes way, nobody is pushed back in, and a
// pushed drone is not driven into a dead end ahead of a drone heading in. When the depth-first
// pushes of a standoff fail, a breadth-first chain of drones to the nearest free node is shifted
// one node (Shift). With vanish at goal, a
// drone may head for a node one drone flies toward when one of the two vanishes there first.
// Keeps scratch arrays between calls (not thread-safe; copy one per thread).
class FleetStep {
 public:
  FleetStep(std::shared_ptr<const ShortestPaths> paths, bool vanish_at_goal);
  // Decisions fixed from outside (a gridlock repair's plan, FleetRepair): action[i] is drone i's
  // action (kNoNode: decided by the rule), and no other drone may take a node v with
  // blocked[v] != 0 (the nodes the pinned drones still have to pass).
  struct Pins {
    std::span<const NodeId> action;
    std::span<const char> blocked;
  };
  // actions[i] = the node drone i names this step (its own node = wait; on an edge, its end).
  // With pins, the pinned drones decide first; false (and every drone waits or flies on) when a
  // pinned action is not safe this step (taken, head-on or a swap): the caller drops the pins.
  bool Decide(std::span<const DroneState> drones, std::vector<NodeId>* actions,
              const Pins* pins = nullptr);
  // Lifelong make-way (off by default; one-shot episodes never set it): with vanish_at_goal
  // false, an arrived (idle) drone is not a fixed obstacle but decides last, waits unless a
  // drone that decides before it needs its node, and then is pushed to a neighbour. Only for
  // worlds whose idle drones can move (LifelongConfig::idle_moves).
  void set_idle_yield(bool on) { idle_yield_ = on; }
  bool idle_yield() const { return idle_yield_; }

 private:
  static constexpr DroneId kParked = -2;  // a parked drone (stay-at-goal): never moves again
  // Decides drone i (must_leave: waiting is not an option; avoid: a node it may not take).
  bool Push(DroneId i, bool must_leave, NodeId avoid = kNoNode);
  DroneId OccupantAt(NodeId v) const { return occ_stamp_[v] == stamp_ ? occupant_[v] : kNoDrone; }
  DroneId ClaimAt(NodeId v) const { return claim_stamp_[v] == stamp_ ? claim_[v] : kNoDrone; }
  // Every change of a claim, a decision or an action goes through these and is logged, so a
  // failed attempt can be undone (Rollback to the log's size before it).
  void Claim(NodeId v, DroneId d);
  void Unclaim(NodeId v);
  void Set(DroneId i, NodeId action);  // decided, with this action
  void Rollback(size_t mark);
  bool InFlight(NodeId from, NodeId to) const;
  bool Blocked(NodeId v) const { return !blocked_.empty() && blocked_[v] != 0; }
  bool DecidePinned(const Pins& pins);  // Set + Claim for every pinned drone; false if unsafe
  // Steps drone a needs to reach a node off every shortest path of drone b, never entering b's
  // node or a node held or claimed by another drone; the first hop in *hop. kUnreachable if none.
  int Escape(DroneId a, DroneId b, NodeId* hop);
  // A fresh mark for path_stamp_/seen_stamp_ (the searches of Escape and Shift).
  uint32_t NextSearchStamp();
  bool Tight(NodeId from, NodeId to, int steps, std::span<const int> dist) const {
    return dist[from] < kUnreachable && steps + dist[to] == dist[from];
  }
  // Whether the edge from->to is a bridge whose far side (the part of the graph reached only
  // through it) is a tree (the smaller side when both are): flying from->to enters a dead end.
  bool EntersDeadEnd(NodeId from, NodeId to) const {
    return std::binary_search(
        dead_end_entries_.begin(), dead_end_entries_.end(),
        (static_cast<uint64_t>(static_cast<uint32_t>(from)) << 32) | static_cast<uint32_t>(to));
  }
  void FindDeadEnds();  // fills dead_end_entries_ (bridges, by an iterative DFS)
  // Moves drone d one node along a shortest chain of undecided drones to a free node (each drone
  // follows the one ahead of it), never into `avoid`; false if no such chain within kShiftLimit
  // nodes.
  bool Shift(DroneId d, NodeId avoid);
  static constexpr size_t kShiftLimit = 512;
  std::vector<NodeId> shift_queue_;

  std::shared_ptr<const ShortestPaths> paths_;
  bool vanish_at_goal_ = true;
  bool idle_yield_ = false;
  std::span<const DroneState> drones_;
  std::vector<NodeId>* actions_ = nullptr;
  std::span<const char> blocked_;  // this step's pins' blocked nodes (empty: none)
  std::vector<DroneId> occupant_, claim_;
  std::vector<uint32_t> occ_stamp_, claim_stamp_;
  uint32_t stamp_ = 0;
  std::vector<char> decided_;
  std::vector<uint64_t> flights_;  // (from << 32 | to) of drones on an edge, sorted
  // (from << 32 | to) of every edge that enters a dead-end region (EntersDeadEnd), sorted; fixed
  // by the graph.
  std::vector<uint64_t> dead_end_entries_;
  std::vector<DroneId> order_;
  struct Undo {
    enum Kind : uint8_t { kClaim, kDrone } kind;
    int32_t index;   // node (claim) or drone
    uint32_t stamp;  // claim stamp, or decided
    int32_t value;   // claiming drone, or action
  };
  std::vector<Undo> undo_;
  std::vector<int> priority_;  // rank in this step's priority order (smaller = first)
  // Escape searches: on-path marks of the other drone, distances and first hops.
  std::vector<uint32_t> path_stamp_, seen_stamp_;
  std::vector<int> esc_dist_;
  std::vector<NodeId> esc_hop_;
  uint32_t search_stamp_ = 0;
};

}  // namespace skylane
