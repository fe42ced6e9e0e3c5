#include "common/train/distil_source.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "common/core/rules.h"
#include "common/paths/remaining_cost.h"

namespace skylane {

namespace {
// The simulated world's step limit: larger than any episode (it never ends a branch by itself).
constexpr int kSimulationSteps = 10000000;

PlanConfig LabelPlan(int depth, bool search_base) {
  PlanConfig plan;
  plan.depth = depth;
  plan.others = PlanOthers::kSearch;  // or the model given to set_plan_others_model
  plan.search_base = search_base;
  return plan;
}
}  // namespace

const char* ToString(DistilSource s) { return s == DistilSource::kRollout ? "rollout" : "none"; }

DistilSource ParseDistilSource(const std::string& text) {
  if (text == "none") return DistilSource::kNone;
  if (text == "rollout") return DistilSource::kRollout;
  throw std::invalid_argument("--distil: expected none or rollout, got '" + text.substr(0, 40) +
                              "'");
}

DistilLabeller::DistilLabeller(const Mlp& net, std::shared_ptr<const Encoder> encoder,
                               double input_skip, int skip_offset, bool shield,
                               int shield_lookahead, int depth, bool search_base, Policy* others,
                               const SearchPolicy& search)
    : planner_(net, encoder, input_skip, skip_offset, shield, shield_lookahead,
               LabelPlan(depth, search_base)),
      base_(net, encoder, input_skip, skip_offset, shield, shield_lookahead),
      others_(others),
      search_(search),
      plan_(LabelPlan(depth, search_base)),
      world_(search.paths().graph_ptr(),
             [&] {
               WorldConfig wc;
               wc.vanish_at_goal = search.config().vanish_at_goal;
               wc.max_steps = kSimulationSteps;
               return wc;
             }()),
      max_steps_(DefaultMaxSteps(search.paths())) {
  planner_.set_plan_others_model(others);
}

double DistilLabeller::Rollout(const Observation& obs, NodeId first, bool self_search) {
  world_.Reset(std::vector<DroneState>(obs.drones.begin(), obs.drones.end()), obs.step);
  const int cost0 = world_.team_cost();
  std::vector<NodeId> joint(obs.drones.size());
  for (int t = 0; t < max_steps_ && !world_.done(); ++t) {
    const std::vector<DroneState>& now = world_.drones();
    for (DroneId i = 0; i < static_cast<DroneId>(now.size()); ++i) {
      const DroneState& d = now[i];
      if (!d.Active() || d.pos.OnEdge()) {
        joint[i] = IdleAction(d);
      } else if (i == obs.self) {
        joint[i] = t == 0        ? first
                   : self_search ? search_.Act(Observe(world_, i))
                                 : base_.Act(Observe(world_, i));
      } else {
        joint[i] = (others_ ? others_ : static_cast<Policy*>(&search_))->Act(Observe(world_, i));
      }
    }
    world_.Step(joint);
  }
  const double cost = static_cast<double>(world_.team_cost() - cost0) +
                      plan_.collision_penalty * world_.total_collisions();
  const int rest = RemainingCostBound(world_, &search_.paths());
  return cost + (rest >= kUnreachable ? plan_.collision_penalty : rest);
}

double DistilLabeller::BranchCost(const Observation& obs, NodeId first) {
  const double own = Rollout(obs, first, false);
  return plan_.search_base ? std::min(own, Rollout(obs, first, true)) : own;
}

double DistilLabeller::Gain(const Observation& obs, NodeId label) {
  const NodeId base = Base(obs);
  if (label == base) return 0.0;
  return BranchCost(obs, base) - BranchCost(obs, label);
}

}  // namespace skylane
