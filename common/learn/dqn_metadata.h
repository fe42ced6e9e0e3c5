// The metadata JSON saved with a network's weights: the encoder τ it reads, its Q-head skip, its
// shield and its decision-time rollout, written by the learner and checked field by field when
// a frozen policy is rebuilt from untrusted bytes.
#pragma once

#include <memory>
#include <string>

#include "common/features/encoder.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/rollout_policy.h"

namespace skylane {

// How a frozen network acts, besides its weights and its encoder.
struct DqnSettings {
  double input_skip = 0.0;  // Q(τ, a) += input_skip * τ[skip_offset + a]
  int skip_offset = 0;
  bool shield = false;
  int shield_lookahead = 0;  // steps; 0 = the one-step shield (if shield) or none
  PlanConfig plan;
};

// Metadata JSON of a trained network: the encoder's plus the DQN's Q-head settings.
std::string PolicyMetadataJson(const Encoder& encoder, double input_skip, int skip_offset,
                               bool shield = false, int shield_lookahead = 0,
                               const PlanConfig& plan = {});
// The encoder described by a weights file's metadata JSON, on the given map. Throws
// std::runtime_error naming `what` and the field on bad metadata or a map of another size.
std::shared_ptr<const Encoder> EncoderFromMetadata(const std::string& metadata_json,
                                                   std::shared_ptr<const ShortestPaths> paths,
                                                   const std::string& what);
// The settings in a weights file's metadata JSON (missing fields: their defaults). Throws
// std::runtime_error naming `what` and the field when one has the wrong type or range.
DqnSettings DqnSettingsFromMetadata(const std::string& metadata_json, const std::string& what);

}  // namespace skylane
