// The in-process training environment: a World (under skylane's rules or DRP's) plus a policy for
// every drone the trainer does not fly (the search module, or a frozen DQN copy).
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"
#include "common/train/training_environment.h"

namespace skylane {

class LocalEnvironment : public TrainingEnvironment {
 public:
  // world.rules picks the rule set (a DRP world runs the challenge's DrpConfig, its time limit
  // world.max_steps). Under DRP rules the frozen copies are DRP networks (MakeDrpDqnPolicy) and
  // the team reward of a step is the challenge's cost of it, negated: -1 for every drone not yet
  // at its goal, and on a collision that ends the episode also -(limit - step) for each of them
  // (the challenge counts a drone that never arrives 100), so an episode's rewards sum to minus
  // its challenge cost. The per-drone rewards stay DRP's.
  LocalEnvironment(std::shared_ptr<const ShortestPaths> paths, WorldConfig world,
                   SearchConfig search);
  void Reset(const Task& task, const std::vector<bool>& controlled) override;
  std::span<const DroneState> drones() const override { return world_.drones(); }
  int step() const override { return world_.step(); }
  bool done() const override { return world_.done(); }
  StepResult Step(const std::vector<NodeId>& actions) override;
  void SetOthersPolicy(const std::string& format, const std::string& bytes, int version) override;
  const World& world() const { return world_; }
  // The joint action the last Step applied (the trainer's drones and the others').
  const std::vector<NodeId>& last_joint_action() const { return joint_; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  World world_;
  std::shared_ptr<SearchPolicy> search_;
  std::unique_ptr<Policy> frozen_;
  std::vector<bool> controlled_;
  std::vector<NodeId> joint_;
};
}  // namespace skylane
