// What one drone observes at a step, and the interface every drone policy implements.
#pragma once

#include <span>
#include <string>

#include "common/core/world.h"

namespace skylane {

// A drone's observation (docs/SEARCH.md, paper §2.2): its own index plus every drone's position, start,
// goal and status. Non-owning: valid while the drone vector it views is alive and unchanged.
struct Observation {
  DroneId self = kNoDrone;
  int step = 0;
  std::span<const DroneState> drones;
  const DroneState& me() const { return drones[self]; }
};

inline Observation Observe(const World& world, DroneId self) {
  return Observation{self, world.step(), std::span<const DroneState>(world.drones())};
}

// A decentralised rule: one drone's action (a target node) from its own observation alone.
class Policy {
 public:
  virtual ~Policy() = default;
  virtual NodeId Act(const Observation& obs) = 0;
  virtual std::string name() const = 0;
};

}  // namespace skylane
