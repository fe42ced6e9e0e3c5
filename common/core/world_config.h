// The options of a world: which rule set it enforces, the episode length, skylane's options.
#pragma once

#include <cstdint>
#include <string>

namespace skylane {

enum class CollisionMode : uint8_t { kEndEpisode, kRemoveDrones };
const char* ToString(CollisionMode m);
CollisionMode ParseCollisionMode(const std::string& text);  // "end_episode" | "remove_drones"

// Which rules a world enforces: skylane's (docs/WORLD.md, common/core/skylane_rules.h) or the DRP
// environment's (docs/DRP.md, common/drp/drp_rules.h: continuous positions, a distance collision
// rule, drones pinned at their goal). A DRP world is built by MakeWorld (common/drp).
enum class RuleSetKind : uint8_t { kSkylane, kDrp };
const char* ToString(RuleSetKind r);
RuleSetKind ParseRuleSet(const std::string& text);  // "skylane" | "drp"

struct WorldConfig {
  bool vanish_at_goal = true;  // skylane rules only (DRP drones stay at their goal)
  CollisionMode on_collision = CollisionMode::kEndEpisode;  // skylane rules only
  int max_steps = 100;  // both rule sets (under DRP rules it is the DRP time limit)
  RuleSetKind rules = RuleSetKind::kSkylane;
};

// Throws std::invalid_argument unless 0 < max_steps <= kMaxEpisodeSteps (common/core/graph.h).
void CheckWorldConfig(const WorldConfig& config);

// For tools and solvers that handle skylane's rules only: throws std::invalid_argument naming
// `what` (for example "--compare-optimal") when `rules` is another rule set.
void RequireSkylaneRules(RuleSetKind rules, const std::string& what);

}  // namespace skylane
