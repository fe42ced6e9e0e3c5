#include "common/train/local_environment.h"

#include <stdexcept>

#include "common/learn/dqn.h"
#include "common/learn/dqn_policy.h"

namespace skylane {

LocalEnvironment::LocalEnvironment(std::shared_ptr<const ShortestPaths> paths, WorldConfig world,
                                   SearchConfig search)
    : paths_(std::move(paths)),
      world_(paths_->graph_ptr(), world),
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
  for (int i = 0; i < world_.NumDrones(); ++i) {
    if (!controlled_[i]) joint_[i] = others->Act(Observe(world_, i));
  }
  return world_.Step(joint_);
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
  frozen_ = std::make_unique<DqnPolicy>(bytes, paths_, "policy update v" + std::to_string(version));
}

}  // namespace skylane
