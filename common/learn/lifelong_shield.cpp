#include "common/learn/lifelong_shield.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "common/learn/shield_simulation.h"
#include "common/policy/policy.h"

namespace skylane {

LifelongShield::LifelongShield(std::shared_ptr<const ShortestPaths> paths,
                               const SearchConfig& search, int horizon)
    : horizon_(horizon),
      search_(paths, search),
      fleet_(paths, false),
      use_fleet_(search.rule == SearchRule::kFleet),
      sim_(paths->graph_ptr()) {
  if (horizon <= 0 || horizon > kMaxShieldLookahead) {
    throw std::invalid_argument("lifelong_shield: horizon must be in 1.." +
                                std::to_string(kMaxShieldLookahead) + ", got " +
                                std::to_string(horizon));
  }
  if (search.vanish_at_goal) {
    throw std::invalid_argument(
        "lifelong_shield: lifelong drones stay: vanish_at_goal must be off");
  }
}

int LifelongShield::DefaultHorizon(const Graph& graph) {
  int longest = 0;
  for (const Edge& e : graph.edges()) longest = std::max(longest, e.steps);
  return std::min(longest + 2, kMaxShieldLookahead);
}

void LifelongShield::RuleActions(const World& world, std::vector<NodeId>* out) {
  if (use_fleet_) {  // the fleet rule decides for all at once (what SearchPolicy::Act caches)
    fleet_.Decide(world.drones(), out);
    return;
  }
  out->resize(world.NumDrones());
  for (DroneId i = 0; i < world.NumDrones(); ++i) (*out)[i] = search_.Act(Observe(world, i));
}

bool LifelongShield::Safe(const World& world, const std::vector<NodeId>& first,
                          const std::vector<NodeId>& rule) {
  sim_ = world;
  joint_.resize(rule.size());
  for (size_t i = 0; i < rule.size(); ++i) joint_[i] = first[i] != kNoNode ? first[i] : rule[i];
  for (int t = 0; t < horizon_ && !sim_.done(); ++t) {
    if (t > 0) RuleActions(sim_, &joint_);
    if (sim_.Step(joint_).collisions > 0) return false;
  }
  return true;
}

}  // namespace skylane
