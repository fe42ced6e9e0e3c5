// A lifelong drone's input: its order and its neighbourhood, per legal move, in a size that does
// not grow with the fleet or the map (docs/LIFELONG.md, "Learned drones").
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "common/features/sparse_vector.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"

namespace skylane {

// What the encoder needs of a drone's order besides DroneState::goal (its current target).
struct LifelongOrderView {
  NodeId after_target = kNoNode;  // heading to a pick-up: the order's drop-off; else kNoNode
  int waited = 0;                 // consecutive steps it has stood still with this order
};

// The remaining steps of a drone's order from where it is: to its target (the rest of its edge
// first when on one), then from the target to `after_target` when given. 0 when not active.
int RemainingOrderSteps(const ShortestPaths& paths, const DroneState& d,
                        const LifelongOrderView& order);

// Input layout (all blocks fixed for a map; slots = the map's largest degree + 1):
//   hint   [0, S)           one-hot of the slot the fleet rule chose for this drone
//   slot s [S + s·F, S + (s+1)·F)   the move of slot s (features below), zero when absent
//   global [S + S·F, size)  the drone's order and surroundings
// Slot 0 is waiting; slots 1.. are the neighbours, best first by k(u,v) + d(v, target) (ties:
// lower node id). A slot is valid when its node is among the world's legal actions.
class LifelongEncoder {
 public:
  static constexpr int kSlotFeatures = 16;
  static constexpr int kGlobalFeatures = 8;
  static constexpr int kAheadNodes = 8;  // nodes of the shortest path ahead looked at
  // `hops`: the radius (in edges) of the neighbourhood whose drones are counted. Throws
  // std::invalid_argument when hops < 0 or the graph is empty.
  explicit LifelongEncoder(std::shared_ptr<const ShortestPaths> paths, int hops = 2);

  int slots() const { return slots_; }
  int size() const { return slots_ + slots_ * kSlotFeatures + kGlobalFeatures; }
  int hint_offset() const { return 0; }
  int hops() const { return hops_; }

  // τ for drone obs.self, AT a node and active. `legal`: the world's legal actions for it;
  // `predicted`: every drone's action under the fleet rule this step (what the others will do,
  // and the hint). Fills the node of each slot (kNoNode where there is none) and the valid
  // slots (ascending). Throws std::invalid_argument when the drone is not AT a node, or a legal
  // action is neither its node nor a neighbour.
  void Encode(const Observation& obs, std::span<const NodeId> legal,
              std::span<const NodeId> predicted, const LifelongOrderView& order, SparseVector* tau,
              std::vector<NodeId>* slot_nodes, std::vector<int>* valid);

 private:
  struct Ball {
    int nodes = 0;
    int busy = 0;
    int idle = 0;
  };
  void Index(const Observation& obs, std::span<const NodeId> predicted);
  Ball CountAround(NodeId v, NodeId skip);
  bool Marked(NodeId v) const { return at_stamp_[v] == stamp_; }

  std::shared_ptr<const ShortestPaths> paths_;
  int hops_;
  int slots_;
  double max_edge_ = 1;   // longest edge in steps
  double dist_norm_ = 1;  // the largest distance from node 0 (a diameter's half at least)
  // Per node, for the observation being encoded (valid where *_stamp_ == stamp_).
  uint32_t stamp_ = 0;
  std::vector<uint32_t> at_stamp_, inbound_stamp_, into_stamp_, seen_stamp_;
  std::vector<DroneId> at_;   // the drone AT the node
  std::vector<int> inbound_;  // drones on an edge ending at the node
  std::vector<int> soonest_;  // the fewest steps one of them still needs
  std::vector<int> into_;     // drones AT another node the fleet rule moves into it
  std::vector<NodeId> frontier_, next_frontier_;
  uint32_t search_mark_ = 0;                       // seen_stamp_'s mark of the current ball search
  std::span<const DroneState> obs_drones_;         // the drones of the observation being encoded
  std::vector<std::pair<int64_t, NodeId>> moves_;  // scratch: (k + d(v, target), v)
  std::vector<NodeId> heading_to_me_;  // scratch: where drones flying toward u come from
};

}  // namespace skylane
