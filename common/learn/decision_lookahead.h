// Decision-time rollout for a frozen DQN drone: each valid action tried in a simulated world, the
// network flying greedy after it, and the action whose rollout costs the team least taken.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane {

// The deepest search a weights file may ask for (decisions of the drone itself before the
// rollout).
constexpr int kMaxPlanDepth = 4;

// What the other drones fly in the simulation: the search module (exact for one drone among
// search drones, MARL-SA's round 1) or this same network (a team of copies: the drones before
// this one are planned first, one at a time, and fly their choices in the first simulated step;
// after it, and for the drones after this one, the network without rollout).
enum class PlanOthers { kSearch, kNetwork };
const char* ToString(PlanOthers o);
PlanOthers ParsePlanOthers(const std::string& s);  // "search" | "network"; throws otherwise

struct PlanConfig {
  int depth = 0;  // the drone's own decisions tried before the rollout; 0 = off (greedy on Q)
  PlanOthers others = PlanOthers::kSearch;
  double collision_penalty = 1000.0;  // a collision's cost in steps, on top of the team cost
  // Each branch is also rolled out with the drone on the search module after its tried actions,
  // and the cheaper of the two rollouts counts (no worse than either base policy).
  bool search_base = false;
};

// Rollout policy improvement (Bertsekas & Tsitsiklis' rollout algorithm; Tesauro & Galperin
// 1996): from an observation where the drone decides (active, at a node), every valid action is
// stepped in a copy of the world, then (depth > 1) every valid action at the drone's next
// decisions, and from there the episode is flown to its end with this drone on the network's
// base action and the others on `others`. The action of the cheapest rollout (team cost from
// now, plus collision_penalty per collision) is taken; the base action wins ties, so where the
// simulation is exact (one drone among search drones) the episode costs no more than with the
// base action at every decision.
class DecisionLookahead {
 public:
  // base(obs): the drone's action without planning (the network's greedy action, through its
  // shield if it has one); the simulated copies of the network (PlanOthers::kNetwork) fly it too.
  using BaseFunction = std::function<NodeId(const Observation&)>;
  // candidates(obs, &out): the actions the planner chooses among (each valid action as the drone
  // would take it, e.g. after its shield), without repeats.
  using CandidatesFunction = std::function<void(const Observation&, std::vector<NodeId>*)>;
  DecisionLookahead(const SearchPolicy& search, PlanConfig config, BaseFunction base,
                    CandidatesFunction candidates);
  // The other drones in the simulation fly `model` instead of config().others (for instance a
  // second instance of the frozen network they really fly; null = config().others). Not owned.
  void set_others_model(Policy* model) { others_model_ = model; }

  const PlanConfig& config() const { return config_; }
  NodeId Plan(const Observation& obs);
  int64_t simulated_steps() const { return simulated_steps_; }

 private:
  // The cost of the branch that starts with `first` for drone `self` in the state
  // (drones, step), `depth` decisions tried in all (1: only `first`, then the rollout).
  // `fixed[i]` (kNoNode: none): drone i's action in the first step, chosen before this one's.
  double BranchCost(const std::vector<DroneState>& drones, int step, DroneId self, NodeId first,
                    int depth, const std::vector<NodeId>& fixed);
  double Rollout(const std::vector<DroneState>& drones, int step, DroneId self, NodeId first,
                 int depth, bool self_search, const std::vector<NodeId>& fixed);
  // The cheapest branch from this state, self deciding; *best gets its first action.
  double BestCost(const std::vector<DroneState>& drones, int step, DroneId self, int depth,
                  NodeId* best, const std::vector<NodeId>& fixed);

  PlanConfig config_;
  BaseFunction base_;
  CandidatesFunction candidates_;
  World world_;
  SearchPolicy search_;
  Policy* others_model_ = nullptr;
  int max_steps_ = 0;  // steps a rollout is flown at most (the map's default episode limit)
  int64_t simulated_steps_ = 0;
};

}  // namespace skylane
