// The interface a world's rules implement: reset, step, legal actions, occupancy, clone.
#pragma once

#include <memory>
#include <vector>

#include "common/core/episode_state.h"
#include "common/core/graph.h"
#include "common/core/step_result.h"
#include "common/core/types.h"
#include "common/core/world_config.h"

namespace skylane {

// A rule set owns what its rules need beyond EpisodeState (DRP keeps continuous positions) and
// mirrors its drones into EpisodeState::drones after every Reset and Step, so that code written
// against DroneState (policies, the wire, replays) reads every rule set the same way. World
// checks the calls (done, action count) before they reach a rule set. Episode modes (one-shot
// today) are options a rule set reads from its own configuration; docs/WORLD.md says how to add
// a rule set or a mode.
class RuleSet {
 public:
  virtual ~RuleSet() = default;
  virtual std::unique_ptr<RuleSet> Clone() const = 0;
  virtual RuleSetKind kind() const = 0;

  // Starts an episode on `task`; throws std::invalid_argument when the task is invalid here.
  virtual void Reset(const Task& task, EpisodeState* state) = 0;
  // Starts from a mid-episode state (a lookahead from an observation): these drones at `step`.
  // Rule sets whose state DroneState cannot describe throw std::logic_error (the default).
  virtual void ResetFrom(const std::vector<DroneState>& drones, int step, EpisodeState* state);
  // One simultaneous move; actions.size() == state->drones.size() and !state->done (checked).
  virtual StepResult Step(const std::vector<NodeId>& actions, EpisodeState* state) = 0;

  // The actions drone i may choose now, ascending by node id.
  virtual void LegalActions(const EpisodeState& state, DroneId i,
                            std::vector<NodeId>* out) const = 0;
  // True when drone d blocks node n (for planners and shields reading DroneState).
  virtual bool Occupies(const DroneState& d, NodeId n) const = 0;
};

}  // namespace skylane
