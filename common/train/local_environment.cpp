#include "common/train/local_environment.h"

#include <stdexcept>

#include "common/drp/world_factory.h"
#include "common/learn/dqn.h"
#include "common/learn/dqn_policy.h"
#include "common/train/drp_dqn_policy.h"

namespace skylane {

LocalEnvironment::LocalEnvironment(std::shared_ptr<const ShortestPaths> paths, WorldConfig world,
                                   SearchConfig search)
    : paths_(std::move(paths)),
      world_(MakeWorld(paths_->graph_ptr(), world)),
      search_(std::make_shared<SearchPolicy>(paths_, search)) {}

void LocalEnvironment::Reset(const Task& task, const std::vector<bool>& controlled) {
  world_.Reset(task);
  controlled_ = controlled;
  controlled_.resize(task.NumDrones(), false);
}

StepResult LocalEnvironment::Step(const std::vector<NodeId>& actions) {
  joint_ = actions;
  joint_.resize(world_.NumDrones(), kNoNode);
  Policy* others = frozen_ ? frozen_.get() : static_cast<Policy*>(search_.get());
  const bool drp = world_.config().rules == RuleSetKind::kDrp;
  int waiting = 0;  // DRP: drones not yet at their goal before the step
  for (int i = 0; i < world_.NumDrones(); ++i) {
    const DroneState& d = world_.drones()[i];
    if (drp && !d.Active()) {
      joint_[i] = d.goal;  // pinned at its goal
      continue;
    }
    ++waiting;
    if (!controlled_[i]) joint_[i] = others->Act(Observe(world_, i));
  }
  StepResult r = world_.Step(joint_);
  if (drp) {
    r.team_reward = -waiting;
    if (r.collisions > 0 && world_.terminated()) {
      int crashed = 0;
      for (const DroneState& d : world_.drones()) crashed += d.status == DroneStatus::kCrashed;
      r.team_reward -= static_cast<double>(crashed) * (world_.config().max_steps - world_.step());
    }
  }
  return r;
}

void LocalEnvironment::SetOthersPolicy(const std::string& format, const std::string& bytes,
                                       int version) {
  if (bytes.empty()) {
    frozen_.reset();
    return;
  }
  if (format != kDqnWeightsFormat) {
    throw std::invalid_argument("unknown policy format '" + format + "'");
  }
  const std::string what = "policy update v" + std::to_string(version);
  if (world_.config().rules == RuleSetKind::kDrp) {
    frozen_ = MakeDrpDqnPolicy(bytes, paths_, &world_, what);
  } else {
    frozen_ = std::make_unique<DqnPolicy>(bytes, paths_, what);
  }
}

}  // namespace skylane
