// Decision-time rollout around any drone policy: each candidate action tried in a simulated world,
// the base policy flying after it, and the action whose rollout costs the team least taken.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane {

// The deepest search a weights file may ask for (decisions of the drone itself before the
// rollout).
constexpr int kMaxPlanDepth = 4;

// What the other drones fly in the simulation: the search module (exact for one drone among
// search drones, MARL-SA's round 1) or copies of the base policy (a team of copies: the drones
// before this one are planned first, one at a time, and fly their choices in the first simulated
// step; after it, and for the drones after this one, the base policy without rollout). The text
// forms are "search" and "network" (the weights' metadata and --plan-others name the copies of a
// network so).
enum class PlanOthers { kSearch, kCopies };
const char* ToString(PlanOthers o);
PlanOthers ParsePlanOthers(const std::string& s);  // "search" | "network"; throws otherwise

struct PlanConfig {
  int depth = 0;  // the drone's own decisions tried before the rollout; 0 = off (the base policy)
  PlanOthers others = PlanOthers::kSearch;
  double collision_penalty = 1000.0;  // a collision's cost in steps, on top of the team cost
  // Each branch is also rolled out with the drone on the search module after its tried actions,
  // and the cheaper of the two rollouts counts (no worse than either base policy).
  bool search_base = false;
};

// Rollout policy improvement (Bertsekas & Tsitsiklis' rollout algorithm; Tesauro & Galperin
// 1996): from an observation where the drone decides (active, at a node), every candidate action
// is stepped in a copy of the world, then (depth > 1) every candidate at the drone's next
// decisions, and from there the episode is flown to its end with this drone on the base policy
// and the others on config().others. The action of the cheapest rollout (team cost from now,
// plus collision_penalty per collision, plus the least steps the drones still flying need when
// the rollout stops) is taken; the base action wins ties, so where the simulation is exact (for
// instance one drone among search drones) the episode costs no more than with the base policy at
// every decision. A drone that does not decide (inactive, on an edge) gets the base's action.
//
// The base is called on simulated observations as well as on real ones, so its action must
// depend on the observation alone (the search module, the fleet rule, a plan replay, a frozen
// network); a base that keeps counters must tell the simulated calls apart itself.
class RolloutPolicy : public Policy {
 public:
  // candidates(obs, &out): the actions the rollout chooses among (each valid action as the drone
  // would take it, e.g. after a shield), without repeats; empty = the drone's legal actions.
  using CandidatesFunction = std::function<void(const Observation&, std::vector<NodeId>*)>;
  // `base` (not owned) must outlive this; `search` gives the map, the world's vanish-at-goal
  // rule and the search module the simulation flies (PlanOthers::kSearch, search_base).
  RolloutPolicy(Policy& base, const SearchPolicy& search, PlanConfig config,
                CandidatesFunction candidates = {});
  RolloutPolicy(const RolloutPolicy&) = delete;
  RolloutPolicy& operator=(const RolloutPolicy&) = delete;

  NodeId Act(const Observation& obs) override;
  std::string name() const override { return "rollout-" + base_.name(); }

  // The other drones in the simulation fly `model` instead of config().others (for instance a
  // second instance of the frozen network they really fly; null = config().others). Not owned.
  void set_others_model(Policy* model) { others_model_ = model; }
  const PlanConfig& config() const { return config_; }
  Policy& base() const { return base_; }
  int64_t simulated_steps() const { return simulated_steps_; }

 private:
  void Candidates(const Observation& obs, std::vector<NodeId>* out);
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

  Policy& base_;
  PlanConfig config_;
  CandidatesFunction candidates_;
  World world_;
  SearchPolicy search_;
  Policy* others_model_ = nullptr;
  int max_steps_ = 0;  // steps a rollout is flown at most (the map's default episode limit)
  int64_t simulated_steps_ = 0;
};

}  // namespace skylane
