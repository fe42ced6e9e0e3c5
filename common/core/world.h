// The world: an environment with Reset(task) and Step(joint action) -> StepResult, a thin facade
// over the rule set it enforces (skylane's, common/core/skylane_rules.h, or DRP's, built by
// MakeWorld in common/drp). Nothing else mutates an episode.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/core/drone_state.h"
#include "common/core/episode_state.h"
#include "common/core/graph.h"
#include "common/core/rule_set.h"
#include "common/core/step_result.h"
#include "common/core/task.h"
#include "common/core/types.h"
#include "common/core/world_config.h"

namespace skylane {

class World {
 public:
  // A world under skylane's rules; throws std::invalid_argument on a bad max_steps, or when
  // config.rules names another rule set (those are built by MakeWorld, common/drp).
  World(std::shared_ptr<const Graph> graph, WorldConfig config = {});
  // A world under `rules` (config.rules must be rules->kind()).
  World(std::shared_ptr<const Graph> graph, WorldConfig config, std::unique_ptr<RuleSet> rules);
  World(const World& other);
  World& operator=(const World& other);
  World(World&&) noexcept = default;
  World& operator=(World&&) noexcept = default;
  ~World() = default;

  // Starts an episode; throws std::invalid_argument when the task is invalid for this map.
  // The number of drones may differ from the previous episode.
  void Reset(const Task& task);
  // Starts from a mid-episode state instead: these drones (their starts and goals make the task)
  // at step `step`, not done, no collision counted (a lookahead from an observation). Throws
  // std::logic_error under rule sets whose state DroneState cannot describe (DRP), and
  // std::invalid_argument on a drone outside the map.
  void Reset(const std::vector<DroneState>& drones, int step);
  // One simultaneous move of every drone. actions[i] is the target node of drone i; ignored for
  // drones on edges or not active. Throws std::logic_error after the episode is done and
  // std::invalid_argument when actions.size() != NumDrones().
  StepResult Step(const std::vector<NodeId>& actions);

  const Graph& graph() const { return *graph_; }
  const std::shared_ptr<const Graph>& graph_ptr() const { return graph_; }
  const WorldConfig& config() const { return config_; }
  // The rules this world enforces (common/drp's DrpEpisodeOf reads DRP's state through it).
  const RuleSet& rule_set() const { return *rules_; }
  const Task& task() const { return state_.task; }
  const std::vector<DroneState>& drones() const { return state_.drones; }
  int NumDrones() const { return static_cast<int>(state_.drones.size()); }
  int NumActive() const;
  int step() const { return state_.step; }
  bool done() const { return state_.done; }
  bool terminated() const { return state_.terminated; }
  bool truncated() const { return state_.truncated; }
  int team_cost() const;  // sum of per-drone costs so far
  int arrived() const;    // drones that reached their goal
  int total_collisions() const { return state_.total_collisions; }
  // True when a drone occupies (blocks) a node under this world's rules: active and AT it
  // (vanished drones block nothing).
  bool Occupies(const DroneState& d, NodeId n) const { return rules_->Occupies(d, n); }
  // The actions drone i may choose now under this world's rules, ascending by node id.
  void LegalActions(DroneId i, std::vector<NodeId>* out) const {
    rules_->LegalActions(state_, i, out);
  }

 private:
  std::shared_ptr<const Graph> graph_;
  WorldConfig config_;
  std::unique_ptr<RuleSet> rules_;
  EpisodeState state_;
};

}  // namespace skylane
