// A frozen, greedy DQN as a drone Policy, rebuilt from the saved-weights bytes (the same bytes
// the learner writes to disk and sends in a policy-update message).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "common/core/world.h"
#include "common/learn/decision_lookahead.h"
#include "common/learn/dqn.h"
#include "common/learn/encoder.h"
#include "common/learn/mlp.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/policy_registry.h"
#include "common/policy/search_policy.h"

namespace skylane {

// The longest lookahead a weights file may ask its shield for (steps).
constexpr int kMaxShieldLookahead = 1000;

class DqnPolicy : public Policy {
 public:
  // Throws std::runtime_error (naming `what`) on bad bytes or when the network was trained for
  // a map with a different number of nodes.
  DqnPolicy(const std::string& weight_bytes, std::shared_ptr<const ShortestPaths> paths,
            const std::string& what = "weights");
  // From a network already in memory (the learner's own copy).
  DqnPolicy(Mlp net, std::shared_ptr<const Encoder> encoder, double input_skip, int skip_offset,
            bool shield = false, int shield_lookahead = 0, PlanConfig plan = {});
  DqnPolicy(const DqnPolicy&) = delete;  // the lookahead calls back into this object
  DqnPolicy& operator=(const DqnPolicy&) = delete;

  NodeId Act(const Observation& obs) override;
  std::string name() const override { return "dqn"; }

  const Mlp& net() const { return net_; }
  const Encoder& encoder() const { return *encoder_; }
  bool shield() const { return shield_; }
  int shield_lookahead() const { return shield_lookahead_; }
  // The decision-time rollout (depth 0 = off): the action is the one DecisionLookahead finds
  // best among the valid actions as the shield (if any) lets them through, instead of the greedy
  // one. Set from the weights' metadata; skylane-eval --plan-depth overrides it.
  const PlanConfig& plan() const { return plan_; }
  void set_plan(const PlanConfig& plan);
  // The other drones in the rollout's simulation fly `model` (not owned; null = plan().others).
  void set_plan_others_model(Policy* model);
  // Decisions where the network left the search module's choice, and of those the ones a
  // shield turned back to it.
  int64_t deviations() const { return deviations_; }
  int64_t vetoed() const { return vetoed_; }

 private:
  // The network's Q-values (with the skip) at an observation, and the valid actions there.
  void QValues(const Observation& obs, std::vector<MlpScalar>* q, std::vector<int>* valid);
  NodeId Greedy(const Observation& obs);  // argmax of Q + skip over the valid actions
  // What the drone does when its network proposes `proposal` (through the shield, if any), and
  // its action without the decision-time rollout (the greedy proposal).
  NodeId Guarded(const Observation& obs, NodeId proposal);
  NodeId BaseAction(const Observation& obs);
  // With the shield: a deviation from the search module's choice is taken only when no other
  // drone is at, flying to or from, or predicted to enter (by the search module or by this same
  // network) the node it leads to; otherwise the drone takes the search module's choice.
  NodeId Shielded(const Observation& obs, NodeId greedy);
  // With the lookahead shield (shield_lookahead H > 0): a deviation is taken only when the world,
  // stepped from this observation with the joint action `first` (kNoNode: that drone's search
  // module choice) and then with every drone on the search module, has no collision within H
  // steps, so the search module's choice stays a safe fallback. The drones before this one are
  // taken to fly this network (with this shield), the ones after it the search module: exact
  // for drone 0 among search drones, and for a team of copies.
  bool LookaheadSafe(const Observation& obs, const std::vector<NodeId>& first);

  Mlp net_;
  PlanConfig plan_;
  std::unique_ptr<DecisionLookahead> lookahead_;  // engaged when plan_.depth > 0
  Policy* plan_others_model_ = nullptr;
  bool shield_ = false;
  int shield_lookahead_ = 0;
  int64_t deviations_ = 0, vetoed_ = 0;
  std::unique_ptr<World> lookahead_world_;
  std::unique_ptr<SearchPolicy> lookahead_search_;
  std::shared_ptr<const Encoder> encoder_;
  double input_skip_ = 0.0;
  int skip_offset_ = 0;
  SparseVector tau_;
  std::vector<MlpScalar> q_;
  std::vector<int> valid_;
  SparseBatch batch_;
};

// A weights file larger than this is refused before it is read; a training checkpoint (weights,
// optimiser state and replay memory) larger than kMaxCheckpointFileBytes.
constexpr uint64_t kMaxWeightsFileBytes = uint64_t{256} << 20;
constexpr uint64_t kMaxCheckpointFileBytes = uint64_t{4} << 30;

// Reads a weights (or checkpoint) file through ReadRegularFile: a regular file of at most
// max_bytes; throws std::runtime_error naming the file when it is missing, not a regular file or
// too large.
std::string ReadWeightsFile(const std::string& path, uint64_t max_bytes = kMaxWeightsFileBytes);
// Writes bytes to `path` atomically (temporary file in the same folder, then rename).
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// The encoder described by a weights file's metadata JSON, on the given map.
// Metadata JSON of a trained network: the encoder's plus the DQN's Q-head settings.
std::string PolicyMetadataJson(const Encoder& encoder, double input_skip, int skip_offset,
                               bool shield = false, int shield_lookahead = 0,
                               const PlanConfig& plan = {});
std::shared_ptr<const Encoder> EncoderFromMetadata(const std::string& metadata_json,
                                                   std::shared_ptr<const ShortestPaths> paths,
                                                   const std::string& what);

// Every format skylane-drone understands: kSearchPolicyFormat and kDqnWeightsFormat
// ("skylane.dqn.v1", the learner's frozen DqnPolicy). A new format is one Register call here.
void RegisterBuiltinPolicies(PolicyRegistry& registry);

}  // namespace skylane
