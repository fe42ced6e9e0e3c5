// A frozen, greedy DQN as a drone Policy, rebuilt from the saved-weights bytes (the same bytes
// the learner writes to disk and sends in a policy-update message).
#pragma once

#include <memory>
#include <string>

#include "common/learn/dqn.h"
#include "common/learn/encoder.h"
#include "common/learn/mlp.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/policy_registry.h"

namespace skylane {

class DqnPolicy : public Policy {
 public:
  // Throws std::runtime_error (naming `what`) on bad bytes or when the network was trained for
  // a map with a different number of nodes.
  DqnPolicy(const std::string& weight_bytes, std::shared_ptr<const ShortestPaths> paths,
            const std::string& what = "weights");
  // From a network already in memory (the learner's own copy).
  DqnPolicy(Mlp net, std::shared_ptr<const Encoder> encoder, double input_skip, int skip_offset,
            bool shield = false);

  NodeId Act(const Observation& obs) override;
  std::string name() const override { return "dqn"; }

  const Mlp& net() const { return net_; }
  const Encoder& encoder() const { return *encoder_; }
  bool shield() const { return shield_; }

 private:
  NodeId Greedy(const Observation& obs);  // argmax of Q + skip over the valid actions
  // With the shield: a deviation from the search module's choice is taken only when no other
  // drone is at, flying to or from, or predicted to enter (by the search module or by this same
  // network) the node it leads to; otherwise the drone takes the search module's choice.
  NodeId Shielded(const Observation& obs, NodeId greedy);

  Mlp net_;
  bool shield_ = false;
  std::shared_ptr<const Encoder> encoder_;
  double input_skip_ = 0.0;
  int skip_offset_ = 0;
  SparseVector tau_;
  std::vector<MlpScalar> q_;
  std::vector<int> valid_;
  SparseBatch batch_;
};

// Reads a weights file (throws naming the file when it is missing or bad).
std::string ReadWeightsFile(const std::string& path);
// Writes bytes to `path` atomically (temporary file in the same folder, then rename).
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// The encoder described by a weights file's metadata JSON, on the given map.
// Metadata JSON of a trained network: the encoder's plus the DQN's Q-head settings.
std::string PolicyMetadataJson(const Encoder& encoder, double input_skip, int skip_offset,
                               bool shield = false);
std::shared_ptr<const Encoder> EncoderFromMetadata(const std::string& metadata_json,
                                                   std::shared_ptr<const ShortestPaths> paths,
                                                   const std::string& what);

// Every format skylane-drone understands: kSearchPolicyFormat and kDqnWeightsFormat
// ("skylane.dqn.v1", the learner's frozen DqnPolicy). A new format is one Register call here.
void RegisterBuiltinPolicies(PolicyRegistry& registry);

}  // namespace skylane
