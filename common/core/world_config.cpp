// The names of the world's enums (drone status, collision mode, rule set, event type) and the
// check of its configuration.
#include "common/core/world_config.h"

#include <stdexcept>

#include "common/core/drone_state.h"
#include "common/core/graph.h"
#include "common/core/step_result.h"

namespace skylane {

const char* ToString(DroneStatus s) {
  switch (s) {
    case DroneStatus::kActive:
      return "active";
    case DroneStatus::kArrived:
      return "arrived";
    case DroneStatus::kCrashed:
      return "crashed";
  }
  return "?";
}

const char* ToString(CollisionMode m) {
  return m == CollisionMode::kEndEpisode ? "end_episode" : "remove_drones";
}

CollisionMode ParseCollisionMode(const std::string& text) {
  if (text == "end_episode") return CollisionMode::kEndEpisode;
  if (text == "remove_drones") return CollisionMode::kRemoveDrones;
  throw std::invalid_argument("unknown collision mode '" + text +
                              "' (expected end_episode or remove_drones)");
}

void CheckWorldConfig(const WorldConfig& config) {
  if (config.max_steps <= 0 || config.max_steps > kMaxEpisodeSteps) {
    throw std::invalid_argument("max_steps must be > 0 and at most " +
                                std::to_string(kMaxEpisodeSteps) + ", got " +
                                std::to_string(config.max_steps));
  }
}

void RequireSkylaneRules(RuleSetKind rules, const std::string& what) {
  if (rules != RuleSetKind::kSkylane) {
    throw std::invalid_argument(what + " handles skylane rules only, not " + ToString(rules) +
                                " rules");
  }
}

const char* ToString(RuleSetKind r) { return r == RuleSetKind::kDrp ? "drp" : "skylane"; }

RuleSetKind ParseRuleSet(const std::string& text) {
  if (text == "skylane") return RuleSetKind::kSkylane;
  if (text == "drp") return RuleSetKind::kDrp;
  throw std::invalid_argument("unknown rule set '" + text + "' (expected skylane or drp)");
}

const char* ToString(EventType t) {
  switch (t) {
    case EventType::kArrived:
      return "arrived";
    case EventType::kVertexCollision:
      return "vertex_collision";
    case EventType::kEdgeCollision:
      return "edge_collision";
    case EventType::kInvalidAction:
      return "invalid_action";
  }
  return "?";
}

}  // namespace skylane
