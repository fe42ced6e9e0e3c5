// What labels the learner's own decisions for the large-margin loss (TrainerConfig::distil), and
// the labeller: the rollout over the learner's network, with which of its labels are kept.
#pragma once

#include <memory>
#include <string>

#include "common/core/world.h"
#include "common/features/encoder.h"
#include "common/learn/dqn_policy.h"
#include "common/learn/mlp.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane {

// Nothing, or the decision-time rollout over the learner's current network (distillation).
enum class DistilSource { kNone, kRollout };
const char* ToString(DistilSource s);  // "none" | "rollout"
// "none" | "rollout"; throws std::invalid_argument naming the value otherwise.
DistilSource ParseDistilSource(const std::string& text);

// Which of the rollout's labels become demonstrations (TrainerConfig's distil_* filters).
struct DistilFilter {
  // A decision is labelled only where the rollout of the label costs the team more than this many
  // steps less than the rollout of the network's own action (both depth 1, the drone on the
  // network after its first step; the gain is 0 where they agree). Negative = every decision.
  double min_gain = -1.0;
  // Below min_gain the decision is labelled with the network's own action (the margin holds the
  // network where it is) instead of not at all.
  bool anchor = false;
  // Decisions where the learner's ε-greedy draw explored (its action is not its greedy one) are
  // not labelled.
  bool greedy_only = false;
  bool active() const { return min_gain >= 0.0 || greedy_only; }
};

// The labeller of one distilled episode: a RolloutPolicy of depth `depth` around a frozen copy of
// the learner's network (flown as the evaluation flies it: skip, shield), the other drones
// simulated as `others` (null: the search module), and what a DistilFilter keeps of its labels.
class DistilLabeller {
 public:
  // `search` gives the map, the world's rules and the search module (copied); `others` (not
  // owned) must outlive this.
  DistilLabeller(const Mlp& net, std::shared_ptr<const Encoder> encoder, double input_skip,
                 int skip_offset, bool shield, int shield_lookahead, int depth, bool search_base,
                 Policy* others, const SearchPolicy& search);
  // The rollout's action at a decision of drone obs.self.
  NodeId Label(const Observation& obs) { return planner_.Act(obs); }
  // The network's own action there (greedy, through the shield): the rollout's base.
  NodeId Base(const Observation& obs) { return base_.Act(obs); }
  // Team cost of the depth-1 rollout from obs's state with obs.self taking `first` and then
  // flying the network (with search_base: the cheaper of that and the search module after
  // `first`), the others on their model; a collision costs PlanConfig's collision_penalty, a
  // rollout cut at the step limit the least steps its drones still need. The cost the rollout
  // compares (RolloutPolicy, depth 1).
  double BranchCost(const Observation& obs, NodeId first);
  // Steps the rollout of the network's own action costs more than that of `label` (0 when equal).
  double Gain(const Observation& obs, NodeId label);

 private:
  double Rollout(const Observation& obs, NodeId first, bool self_search);

  DqnPolicy planner_;  // the network with the rollout
  DqnPolicy base_;     // the same network without it
  Policy* others_;
  SearchPolicy search_;  // a copy: the simulation's own
  PlanConfig plan_;
  World world_;
  int max_steps_ = 0;
};

}  // namespace skylane
