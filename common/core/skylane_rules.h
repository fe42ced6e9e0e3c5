// Skylane's rule set (docs/WORLD.md): discrete edge steps, vertex and head-on edge collisions.
#pragma once

#include <memory>
#include <vector>

#include "common/core/graph.h"
#include "common/core/rule_set.h"
#include "common/core/world_config.h"

namespace skylane {

// What a mode built on skylane's rules changes (the defaults are the one-shot episode).
struct SkylaneRuleOptions {
  // The episode terminates once no drone is active (one-shot). Off for modes where drones wait
  // for more work (lifelong delivery): only a collision (end_episode) or max_steps ends it.
  bool end_when_none_active = true;
  // Vertex and edge collisions are detected. Off only for a free-flow ceiling, where drones pass
  // through each other (no collision events, nobody crashes).
  bool collisions = true;
};

class SkylaneRules final : public RuleSet {
 public:
  // config.rules must be kSkylane; vanish_at_goal and on_collision are read, max_steps too.
  SkylaneRules(std::shared_ptr<const Graph> graph, const WorldConfig& config,
               SkylaneRuleOptions options = {});

  std::unique_ptr<RuleSet> Clone() const override;
  RuleSetKind kind() const override { return RuleSetKind::kSkylane; }
  void Reset(const Task& task, EpisodeState* state) override;
  // Throws std::invalid_argument on a drone outside the map.
  void ResetFrom(const std::vector<DroneState>& drones, int step, EpisodeState* state) override;
  StepResult Step(const std::vector<NodeId>& actions, EpisodeState* state) override;
  void LegalActions(const EpisodeState& state, DroneId i, std::vector<NodeId>* out) const override;
  bool Occupies(const DroneState& d, NodeId n) const override;

 private:
  std::shared_ptr<const Graph> graph_;
  WorldConfig config_;
  SkylaneRuleOptions options_;
};

}  // namespace skylane
