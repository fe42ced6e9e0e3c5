// A lifelong fleet's learned drones: encode → network → masked argmax → lookahead shield → the
// fleet rule's move when every other move is refused (skylane-learner --mode lifelong trains it,
// skylane-eval --mode lifelong --policy dqn flies it; docs/LIFELONG.md, "Learned drones").
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "common/features/lifelong_encoder.h"
#include "common/features/sparse_vector.h"
#include "common/learn/dqn.h"
#include "common/learn/lifelong_dqn_weights.h"
#include "common/learn/lifelong_shield.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane {

// One drone's move after the shield.
struct LifelongMove {
  int slot = -1;          // the encoder's slot flown
  NodeId node = kNoNode;  // its node (the action)
  int64_t refused = 0;    // moves the shield refused before it
  bool deviates = false;  // not the fleet rule's move
};

// Decisions, deviations from the fleet rule and refused moves, summed.
struct LifelongDqnCounts {
  int64_t decisions = 0, deviations = 0, refused = 0;
};

// Per step: Observe(world) once (the fleet rule's move of every drone, the inputs that count
// steps); then per drone that flies a network, Encode, pick a slot, and Shield it, in drone order
// (a move already let through is part of the world the later drones' moves are tried in).
class LifelongDqnPolicy {
 public:
  // `search`: the fleet rule the other drones fly (vanish_at_goal is set false); `shield_horizon`
  // 0: LifelongShield::DefaultHorizon; `deviation_margin` >= 0 (0: none; see
  // ApplyDeviationMargin). Throws std::invalid_argument on a bad hops, horizon or margin.
  LifelongDqnPolicy(std::shared_ptr<const ShortestPaths> paths, int hops, SearchConfig search,
                    int shield_horizon, double deviation_margin = 0.0);
  // The weights' hops, shield look-ahead and deviation margin (as they were trained with).
  LifelongDqnPolicy(std::shared_ptr<const ShortestPaths> paths, const LifelongDqnWeights& weights,
                    SearchConfig search);

  const LifelongEncoder& encoder() const { return encoder_; }
  int shield_horizon() const { return shield_.horizon(); }
  double deviation_margin() const { return deviation_margin_; }

  // Before an episode of `drones` drones.
  void Begin(int drones);
  // Before any drone decides this step.
  void Observe(const World& world);
  // Every drone's move under the fleet rule this step (what a fleet-rule drone flies).
  const std::vector<NodeId>& predicted() const { return predicted_; }
  // Whether drone i decides this step (AT a node, active, with an order, two legal moves or
  // more); when it does, fills tau(), slot_nodes() and valid().
  bool Encode(const World& world, DroneId i);
  const SparseVector& tau() const { return tau_; }
  const std::vector<NodeId>& slot_nodes() const { return slot_nodes_; }
  const std::vector<int>& valid() const { return valid_; }
  // The move drone i (just encoded) flies when it picks `slot`: a slot other than the fleet
  // rule's is flown when the shield finds no collision in the world stepped ahead with it (and
  // the moves let through before it this step); otherwise the next best valid slot by `q`
  // (nullptr: the fleet rule's move at once) is tried, down to the fleet rule's move.
  LifelongMove Shield(const World& world, DroneId i, int slot, const std::vector<MlpScalar>* q);
  // A learned move leaves the fleet rule's only when its Q is more than the deviation margin
  // above the fleet rule's move's: lowers q[s] by the margin for every valid slot s of drone i
  // (just encoded) other than the fleet rule's move. Nothing when the margin is 0.
  void ApplyDeviationMargin(DroneId i, std::vector<MlpScalar>* q) const;
  // Encode, the network's Q-values (with its skip), the deviation margin, the argmax over the
  // valid slots, Shield (the next best by the margined Q): the greedy move of drone i, or the
  // fleet rule's when it does not decide. Counts into `counts`.
  NodeId Greedy(const World& world, DroneId i, const Dqn& net, LifelongDqnCounts* counts);
  // Observe, then every drone with flies[i] != 0 flies Greedy, the others the fleet rule.
  void Decide(const World& world, const Dqn& net, std::span<const char> flies,
              std::vector<NodeId>* actions, LifelongDqnCounts* counts);

 private:
  int SlotOf(NodeId node) const;

  std::shared_ptr<const ShortestPaths> paths_;
  LifelongEncoder encoder_;
  LifelongShield shield_;
  double deviation_margin_;
  Observation obs0_;
  std::vector<NodeId> predicted_, first_, legal_, slot_nodes_;
  std::vector<NodeId> last_node_;
  std::vector<int> waited_, last_order_, valid_;
  std::vector<MlpScalar> q_;
  SparseVector tau_;
};

}  // namespace skylane
