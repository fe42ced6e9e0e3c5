// Lifelong weights (skylane.dqn.v1 bytes whose metadata says "encoder": "lifelong-v1"): the
// network, the encoder it reads and how it was flown in training, read back from untrusted bytes
// field by field; and the acting DQN that computes their Q-values.
#pragma once

#include <memory>
#include <string>

#include "common/features/lifelong_encoder.h"
#include "common/learn/dqn.h"
#include "common/learn/mlp.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/search_policy.h"

namespace skylane {

// The encoder name in the metadata of lifelong weights (skylane.dqn.v1 bytes).
constexpr const char* kLifelongEncoderName = "lifelong-v1";

// A network's inputs: its Q-head skip (Q(τ, a) += input_skip · τ[skip_offset + a]), the
// encoder's radius, the map and the fleet rule it was trained among, and how it was flown in
// training (its shield's look-ahead, its deviation margin), read from the metadata the learner
// writes ("encoder": "lifelong-v1").
struct LifelongDqnWeights {
  Mlp net;
  int hops = 2;
  double input_skip = 0.0;
  int skip_offset = 0;
  SearchRule search_rule = SearchRule::kImproved;
  int shield_lookahead = 0;       // "shield_lookahead"; 0 (absent): LifelongShield::DefaultHorizon
  double deviation_margin = 0.0;  // "deviation_margin"; 0 (absent): none
};

// The "encoder" field of a weights file's metadata ("" when there is none). Throws
// std::runtime_error naming `what` on bad bytes or metadata that is not JSON.
std::string WeightsEncoderName(const std::string& weight_bytes, const std::string& what);
// Lifelong weights rebuilt from their bytes. Throws std::runtime_error naming `what`, the
// metadata entry and the value found: another encoder, no "num_nodes" or a map of another size,
// an entry of the wrong type or range (hops, search_rule, input_skip, skip_offset,
// shield_lookahead, deviation_margin), or an input size or slot count that is not this map's
// lifelong encoder's.
LifelongDqnWeights LifelongWeightsFromBytes(const std::string& weight_bytes,
                                            std::shared_ptr<const ShortestPaths> paths,
                                            const std::string& what);

// A Dqn that computes the Q-values of `weights` (acting only: no replay memory to speak of).
Dqn LifelongActingDqn(const LifelongDqnWeights& weights, const LifelongEncoder& encoder);

}  // namespace skylane
