#include "common/policy/rollout_policy.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "common/core/rules.h"
#include "common/paths/remaining_cost.h"

namespace skylane {

namespace {
// The simulated world's step limit: larger than any episode (it never ends a branch by itself).
constexpr int kMaxPlanWorldSteps = 10000000;
}  // namespace

const char* ToString(PlanOthers o) { return o == PlanOthers::kSearch ? "search" : "network"; }

PlanOthers ParsePlanOthers(const std::string& s) {
  if (s == "search") return PlanOthers::kSearch;
  if (s == "network") return PlanOthers::kCopies;
  throw std::invalid_argument("plan others: expected search or network, got '" + s.substr(0, 40) +
                              "'");
}

RolloutPolicy::RolloutPolicy(Policy& base, const SearchPolicy& search, PlanConfig config,
                             CandidatesFunction candidates)
    : base_(base),
      config_(config),
      candidates_(std::move(candidates)),
      world_(search.paths().graph_ptr(),
             [&] {
               WorldConfig wc;
               wc.vanish_at_goal = search.config().vanish_at_goal;
               wc.max_steps = kMaxPlanWorldSteps;
               return wc;
             }()),
      search_(search),
      max_steps_(DefaultMaxSteps(search.paths())) {}

NodeId RolloutPolicy::Act(const Observation& obs) {
  const DroneState& me = obs.me();
  if (!me.Active() || me.pos.OnEdge() || config_.depth <= 0 ||
      obs.step >= kMaxPlanWorldSteps - max_steps_ * (config_.depth + 1)) {
    return base_.Act(obs);
  }
  const std::vector<DroneState> drones(obs.drones.begin(), obs.drones.end());
  // A team of copies (others simulated as the base, no model given): the drones before this one
  // decide first by this same rule, each knowing the choices of those before it (multiagent
  // rollout, one drone at a time); every copy computes the same choices from the same
  // observation, so this drone's simulation starts from the step its predecessors really take.
  std::vector<NodeId> fixed(drones.size(), kNoNode);
  if (config_.others == PlanOthers::kCopies && !others_model_) {
    for (DroneId j = 0; j < obs.self; ++j) {
      const DroneState& d = drones[j];
      if (!d.Active() || d.pos.OnEdge()) continue;
      NodeId a = kNoNode;
      BestCost(drones, obs.step, j, config_.depth, &a, fixed);
      fixed[j] = a;
    }
  }
  NodeId best = kNoNode;
  BestCost(drones, obs.step, obs.self, config_.depth, &best, fixed);
  return best;
}

void RolloutPolicy::Candidates(const Observation& obs, std::vector<NodeId>* out) {
  if (candidates_) {
    candidates_(obs, out);
  } else {
    LegalActions(search_.paths().graph(), obs.me(), out);
  }
}

double RolloutPolicy::BestCost(const std::vector<DroneState>& drones, int step, DroneId self,
                               int depth, NodeId* best, const std::vector<NodeId>& fixed) {
  const Observation obs{self, step, std::span<const DroneState>(drones)};
  const NodeId base = base_.Act(obs);
  std::vector<NodeId> candidates;
  Candidates(obs, &candidates);
  double best_cost = BranchCost(drones, step, self, base, depth, fixed);
  if (best) *best = base;
  for (NodeId a : candidates) {
    if (a == base) continue;
    const double c = BranchCost(drones, step, self, a, depth, fixed);
    if (c < best_cost) {
      best_cost = c;
      if (best) *best = a;
    }
  }
  return best_cost;
}

double RolloutPolicy::BranchCost(const std::vector<DroneState>& drones, int step, DroneId self,
                                 NodeId first, int depth, const std::vector<NodeId>& fixed) {
  const double own = Rollout(drones, step, self, first, depth, false, fixed);
  if (!config_.search_base) return own;
  return std::min(own, Rollout(drones, step, self, first, depth, true, fixed));
}

double RolloutPolicy::Rollout(const std::vector<DroneState>& drones, int step, DroneId self,
                              NodeId first, int depth, bool self_search,
                              const std::vector<NodeId>& fixed) {
  world_.Reset(drones, step);
  const int cost0 = world_.team_cost();
  std::vector<NodeId> joint(drones.size());
  bool decides = false;  // the branch reached this drone's next decision with depth left
  for (int t = 0; t < max_steps_ && !world_.done(); ++t) {
    const std::vector<DroneState>& now = world_.drones();
    for (DroneId i = 0; i < static_cast<DroneId>(now.size()); ++i) {
      const DroneState& d = now[i];
      if (!d.Active() || d.pos.OnEdge()) {
        joint[i] = IdleAction(d);
      } else if (t == 0 && i != self && fixed[i] != kNoNode) {
        joint[i] = fixed[i];  // a predecessor's choice this step
      } else if (i == self) {
        joint[i] = t == 0        ? first
                   : self_search ? search_.Act(Observe(world_, i))
                                 : base_.Act(Observe(world_, i));
      } else if (others_model_) {
        joint[i] = others_model_->Act(Observe(world_, i));
      } else if (config_.others == PlanOthers::kSearch) {
        joint[i] = search_.Act(Observe(world_, i));
      } else {
        joint[i] = base_.Act(Observe(world_, i));
      }
    }
    world_.Step(joint);
    ++simulated_steps_;
    const DroneState& me = world_.drones()[self];
    if (depth > 1 && !world_.done() && me.Active() && !me.pos.OnEdge()) {
      decides = true;
      break;
    }
  }
  double cost = static_cast<double>(world_.team_cost() - cost0) +
                config_.collision_penalty * world_.total_collisions();
  if (decides) {
    const std::vector<DroneState> next = world_.drones();
    return cost + BestCost(next, world_.step(), self, depth - 1, nullptr,
                           std::vector<NodeId>(next.size(), kNoNode));
  }
  // The rollout stopped: what the drones still flying need at least.
  const int rest = RemainingCostBound(world_, &search_.paths());
  return cost + (rest >= kUnreachable ? config_.collision_penalty : rest);
}

}  // namespace skylane
