// The search module (docs/SEARCH.md): coll(V) evaluation plus a decentralised, priority-based move
// rule.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/paths/shortest_paths.h"
#include "common/policy/fleet_repair.h"
#include "common/policy/fleet_step.h"
#include "common/policy/policy.h"

namespace skylane {

enum class SearchRule : uint8_t {
  // The paper's rule read literally: blocked = a drone AT v, a drone on v->u, or a higher-priority
  // drone
  // whose shortest-path next hop is v; argmax; wait when everything is blocked. Deadlocks.
  kPaper,
  // docs/SEARCH.md: every drone simulates the same rule for all drones in priority
  // order (so it predicts the others' real decisions, not only their next hops), nodes that a
  // drone is flying toward are reserved, a drone may follow one that is leaving, and a drone
  // that stands in the way of a waiting higher-priority drone steps aside (yields).
  kImproved,
  // For fleets (docs/SEARCH.md, "The fleet rule"): priority inheritance with backtracking over
  // reservations (FleetStep), near-linear in the drones per step; resolves corridor standoffs by
  // pushing the lower-priority drone back. coll(V) is the improved rule's.
  kFleet,
};

SearchRule ParseSearchRule(const std::string& text);  // "paper" | "improved" | "fleet"
// The rule a user gets when they ask for the search module and name none (skylane-eval,
// skylane-drone, skylane-learner, a "search" policy with no rule): the fleet rule, the one that
// does not deadlock (docs/SEARCH.md, "Which rule"). SearchConfig's own default stays the improved
// rule, because weights and replays written before a rule was recorded mean that one.
constexpr SearchRule kDefaultSearchRule = SearchRule::kFleet;
constexpr const char* kDefaultSearchRuleName = "fleet";
const char* ToString(SearchRule rule);

struct SearchConfig {
  // Scale of the detour penalty -extra/beta; 0 = automatic: 2 * (longest edge in steps) + 1,
  // which keeps |vc| < 1 for every neighbour and for waiting.
  double beta = 0.0;
  // Must match the world: whether arrived drones vanish (true) or park at their goal (false).
  bool vanish_at_goal = true;
  SearchRule rule = SearchRule::kImproved;
  // Fleet rule only: the gridlock repair (FleetRepair, docs/SEARCH.md "Gridlock repair"). It
  // remembers the episode's steps, so it needs one SearchPolicy deciding for the whole fleet (as
  // skylane-eval's shared search policy), or copies that all see every step's observation; off by
  // default for that reason (one instance per drone that skips steps would disagree).
  bool gridlock_repair = false;
  FleetRepairOptions repair;
};

// Priority of a drone (paper §2.3): fewer remaining steps first, then lower id. Smaller = first.
struct SearchPriority {
  int remaining = 0;
  DroneId id = kNoDrone;
  auto operator<=>(const SearchPriority&) const = default;
};

class SearchPolicy : public Policy {
 public:
  explicit SearchPolicy(std::shared_ptr<const ShortestPaths> paths, SearchConfig config = {});

  // argmax coll(V) for obs.self (its own node = wait). A drone on an edge gets its edge's end.
  NodeId Act(const Observation& obs) override;
  // coll(V) for obs.self, size |V| (docs/SEARCH.md): 0 for the on-path neighbour, -extra/beta for
  // other neighbours and for waiting at its own node, -1 for non-adjacent and blocked nodes. A
  // drone on an edge u->v: 0 at v, -1 elsewhere. An inactive drone: all -1.
  std::vector<double> Coll(const Observation& obs) const;
  // The decision of every drone in the observation under this rule (what each search drone
  // predicts the others will do). Act(obs) == JointActions(obs)[obs.self].
  std::vector<NodeId> JointActions(const Observation& obs) const;

  SearchPriority Priority(const Observation& obs, DroneId drone) const;
  double beta() const { return beta_; }
  const SearchConfig& config() const { return config_; }
  const ShortestPaths& paths() const { return *paths_; }
  std::string name() const override;
  // The gridlock repair's counts (nullptr without it).
  const FleetRepair* repair() const { return repair_.get(); }

 private:
  struct Plan;
  void Simulate(const Observation& obs, DroneId stop_after, Plan* plan) const;
  // Steps drone i needs to get off every shortest path of drone j without crossing j's node
  // (kUnreachable when it cannot); fills escape[x] for every node x.
  int EscapeCost(const Observation& obs, DroneId i, DroneId j, std::vector<int>* escape) const;

  std::shared_ptr<const ShortestPaths> paths_;
  SearchConfig config_;
  double beta_ = 1.0;
  // The fleet rule decides for all drones at once; Act reuses that decision for the other drones
  // of the same observation (compared state by state).
  std::shared_ptr<FleetStep> fleet_;     // per copy (see the copy operations)
  std::shared_ptr<FleetRepair> repair_;  // the fleet rule with gridlock_repair; per copy
  int cached_step_ = -1;
  std::vector<DroneState> cached_drones_;
  std::vector<NodeId> cached_actions_;

 public:
  SearchPolicy(const SearchPolicy& other);
  SearchPolicy& operator=(const SearchPolicy& other);
  SearchPolicy(SearchPolicy&&) noexcept = default;
  SearchPolicy& operator=(SearchPolicy&&) noexcept = default;
};

}  // namespace skylane
