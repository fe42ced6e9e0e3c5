// A frozen DQN under DRP rules: a network trained with skylane-learner --rules drp, rebuilt from
// its weight bytes with its DRP encoder reading one DRP world (docs/DRP.md).
#pragma once

#include <memory>
#include <string>

#include "common/core/world.h"
#include "common/features/drp_encoder.h"
#include "common/learn/dqn_policy.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

// The DRP encoder a weights file's metadata describes, reading `world` (a DRP world on the map of
// `paths`). Throws std::runtime_error naming `what` when the weights were trained under skylane's
// rules (encoder tau-v1), name another encoder or rule set, or were trained for a map of another
// size; the first two are checked first.
std::shared_ptr<const DrpEncoder> DrpEncoderFromMetadata(const std::string& metadata_json,
                                                         std::shared_ptr<const ShortestPaths> paths,
                                                         const World* world,
                                                         const std::string& what);

// The greedy policy of DRP weight bytes flying in `world` (not owned; it must outlive the
// policy). Throws std::runtime_error naming `what` on bad bytes, weights of the other rules, a
// map of another size, or a shield or decision-time rollout in the metadata (both restart a
// world from DroneState, which cannot describe a DRP state).
std::unique_ptr<DqnPolicy> MakeDrpDqnPolicy(const std::string& weight_bytes,
                                            std::shared_ptr<const ShortestPaths> paths,
                                            const World* world, const std::string& what);

}  // namespace skylane
