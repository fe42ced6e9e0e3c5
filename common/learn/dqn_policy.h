// A frozen, greedy DQN as a drone Policy, rebuilt from the saved-weights bytes (the same bytes
// the learner writes to disk and sends in a policy-update message).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "common/features/encoder.h"
#include "common/learn/mlp.h"
#include "common/learn/replay_memory.h"
#include "common/learn/shield_simulation.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/rollout_policy.h"

namespace skylane {

class DqnPolicy : public Policy {
 public:
  // Throws std::runtime_error (naming `what`) on bad bytes or when the network was trained for
  // a map with a different number of nodes.
  DqnPolicy(const std::string& weight_bytes, std::shared_ptr<const ShortestPaths> paths,
            const std::string& what = "weights");
  // From a network already in memory (the learner's own copy).
  DqnPolicy(Mlp net, std::shared_ptr<const Encoder> encoder, double input_skip, int skip_offset,
            bool shield = false, int shield_lookahead = 0, PlanConfig plan = {});
  ~DqnPolicy() override;
  DqnPolicy(const DqnPolicy&) = delete;  // the rollout calls back into this object
  DqnPolicy& operator=(const DqnPolicy&) = delete;

  NodeId Act(const Observation& obs) override;
  std::string name() const override { return "dqn"; }

  const Mlp& net() const { return net_; }
  const Encoder& encoder() const { return *encoder_; }
  bool shield() const { return shield_; }
  int shield_lookahead() const { return shield_lookahead_; }
  // The decision-time rollout (depth 0 = off): the action is the one a RolloutPolicy around this
  // network (greedy, through the shield if any) finds best among the valid actions as the shield
  // lets them through, instead of the greedy one. Set from the weights' metadata; skylane-eval
  // --plan-depth overrides it.
  const PlanConfig& plan() const { return plan_; }
  void set_plan(const PlanConfig& plan);
  // The other drones in the rollout's simulation fly `model` (not owned; null = plan().others).
  void set_plan_others_model(Policy* model);
  // Decisions where the network left the search module's choice, and of those the ones a
  // shield turned back to it.
  int64_t deviations() const { return deviations_; }
  int64_t vetoed() const { return vetoed_; }

 private:
  class Greedy;  // the network without the rollout: the base the RolloutPolicy improves on

  // The network's Q-values (with the skip) at an observation, and the valid actions there.
  void QValues(const Observation& obs, std::vector<MlpScalar>* q, std::vector<int>* valid);
  NodeId GreedyAction(const Observation& obs);  // argmax of Q + skip over the valid actions
  // What the drone does when its network proposes `proposal` (through the shield, if any), and
  // its action without the decision-time rollout (the greedy proposal).
  NodeId Guarded(const Observation& obs, NodeId proposal);
  NodeId BaseAction(const Observation& obs);
  // The rollout's candidates: each valid action as the shield lets it through, without repeats.
  void Candidates(const Observation& obs, std::vector<NodeId>* out);
  // With the shield: a deviation from the search module's choice is taken only when no other
  // drone is at, flying to or from, or predicted to enter (by the search module or by this same
  // network) the node it leads to; otherwise the drone takes the search module's choice.
  // With the lookahead shield (shield_lookahead H > 0), a deviation is taken only when the
  // ShieldSimulation of the joint step finds no collision within H steps, so the search module's
  // choice stays a safe fallback. The drones before this one are taken to fly this network
  // (with this shield), the ones after it the search module: exact for drone 0 among search
  // drones, and for a team of copies.
  NodeId Shielded(const Observation& obs, NodeId greedy);
  bool LookaheadSafe(const Observation& obs, const std::vector<NodeId>& first);

  Mlp net_;
  PlanConfig plan_;
  std::unique_ptr<Greedy> greedy_;
  std::unique_ptr<RolloutPolicy> rollout_;  // engaged when plan_.depth > 0
  Policy* plan_others_model_ = nullptr;
  bool shield_ = false;
  int shield_lookahead_ = 0;
  int64_t deviations_ = 0, vetoed_ = 0;
  std::unique_ptr<ShieldSimulation> shield_simulation_;  // made at the first lookahead check
  std::shared_ptr<const Encoder> encoder_;
  double input_skip_ = 0.0;
  int skip_offset_ = 0;
  SparseVector tau_;
  std::vector<MlpScalar> q_;
  std::vector<int> valid_;
  SparseBatch batch_;
};

}  // namespace skylane
