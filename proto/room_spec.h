// The settings of one room (its world, episodes and step timeout), as the server and the wire see
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/rng.h"
#include "common/core/world.h"
#include "common/drp/drp_episode.h"
#include "common/lifelong/lifelong_rules.h"

namespace skylane {

struct RoomSpec {
  std::string name = "default";
  std::string map = "near-grid9";
  int num_drones = 3;
  uint64_t seed = 1;
  bool vanish_at_goal = true;
  CollisionMode on_collision = CollisionMode::kEndEpisode;
  int max_steps = 0;             // 0 = DefaultMaxSteps of the map
  uint32_t step_timeout_ms = 0;  // 0 = the server's step_timeout_ms
  uint64_t max_episodes = 0;     // 0 = unlimited
  // DRP rooms: the map is a DRP map folder's name, max_steps the time limit (0 = DrpConfig's).
  RuleSetKind rules = RuleSetKind::kSkylane;
  DrpCollision drp_collision = DrpCollision::kTerminated;
  std::vector<NodeId> starts, goals;  // a fixed task for every episode (DRP rooms; empty = drawn)
  // Lifelong rooms (docs/LIFELONG.md): max_steps is the horizon (0 = kDefaultLifelongHorizon).
  bool lifelong = false;
  double order_rate = 50.0;  // per 1,000 steps
  std::vector<NodeId> depots;
  int order_deadline = 0;  // steps after arrival; 0 = none
};

constexpr int kDefaultLifelongHorizon = 10'000;

// The lifelong configuration of episode `episode` of a lifelong room: its seeded order stream.
inline LifelongConfig RoomLifelongConfig(const RoomSpec& spec, uint64_t episode) {
  LifelongConfig c;
  c.stream.rate_per_1000_steps = spec.order_rate;
  c.stream.depots = spec.depots;
  c.stream.deadline_steps = spec.order_deadline;
  c.stream.seed = MixSeed(spec.seed, episode);
  return c;
}

// The world configuration of a room.
inline WorldConfig RoomWorldConfig(const RoomSpec& spec) {
  WorldConfig c;
  c.vanish_at_goal = spec.vanish_at_goal && !spec.lifelong;  // lifelong drones stay
  c.on_collision = spec.on_collision;
  c.max_steps = spec.max_steps;
  c.rules = spec.rules;
  return c;
}

// The DRP options of a room (DRP rooms only; the time limit is the world's max_steps).
inline DrpConfig RoomDrpConfig(const RoomSpec& spec) {
  DrpConfig c;
  c.collision = spec.drp_collision;
  return c;
}

}  // namespace skylane
