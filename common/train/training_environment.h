// Where training episodes happen: the interface the trainer flies its drones through, in process
// (LocalEnvironment) or against skylane-server (tools/learner's networked one).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"

namespace skylane {

// Where the episodes happen. The trainer flies the drones in `controlled`; the environment flies
// the others itself (local: in process; networked: skylane-drone processes) with the policy set
// by SetOthersPolicy.
class TrainingEnvironment {
 public:
  virtual ~TrainingEnvironment() = default;
  virtual void Reset(const Task& task, const std::vector<bool>& controlled) = 0;
  virtual std::span<const DroneState> drones() const = 0;
  virtual int step() const = 0;
  virtual bool done() const = 0;
  // actions[i] for controlled drones; the entries of the other drones are ignored.
  virtual StepResult Step(const std::vector<NodeId>& actions) = 0;
  // Non-controlled drones switch to this policy from the next episode: empty bytes = the search
  // module; otherwise format kDqnWeightsFormat and the weight bytes, frozen and greedy.
  virtual void SetOthersPolicy(const std::string& format, const std::string& bytes,
                               int version) = 0;
};
}  // namespace skylane
