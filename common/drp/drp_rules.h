// The DRP rule set behind a World: the authors' drp_env episode (docs/DRP.md), mirrored into
// DroneState so that code written for skylane's world reads a DRP world the same way.
#pragma once

#include <memory>
#include <vector>

#include "common/core/rule_set.h"
#include "common/core/world.h"
#include "common/drp/drp_episode.h"

namespace skylane {

class DrpRules final : public RuleSet {
 public:
  // The episode's time limit is config.max_steps (it replaces drp.time_limit).
  DrpRules(std::shared_ptr<const Graph> graph, const WorldConfig& config, DrpConfig drp);

  std::unique_ptr<RuleSet> Clone() const override;
  RuleSetKind kind() const override { return RuleSetKind::kDrp; }
  // Throws std::invalid_argument on a bad task (sizes, ids). ResetFrom is not supported: a DRP
  // state has continuous positions that DroneState cannot describe.
  void Reset(const Task& task, EpisodeState* state) override;
  StepResult Step(const std::vector<NodeId>& actions, EpisodeState* state) override;
  // The DRP environment's available actions (its node and neighbours, the edge's end, or its
  // goal once reached).
  void LegalActions(const EpisodeState& state, DroneId i, std::vector<NodeId>* out) const override;
  bool Occupies(const DroneState& d, NodeId n) const override;

  // The continuous episode (positions, observations, info). The world's drones() mirror it: AT
  // `at`, or on the edge start -> target; arrived once reached; cost = steps until the first
  // arrival.
  const DrpEpisode& episode() const { return episode_; }

 private:
  WorldConfig config_;
  DrpEpisode episode_;

  void Mirror(EpisodeState* state) const;
};

// The DRP episode of a world under DRP rules; nullptr under any other rule set.
const DrpEpisode* DrpEpisodeOf(const World& world);

}  // namespace skylane
