// Lifelong delivery: skylane's rules in a mode where orders keep arriving and each drone, once it
// drops one off, waits at its node (occupying it) until it is given the next (docs/LIFELONG.md).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "common/core/rule_set.h"
#include "common/core/skylane_rules.h"
#include "common/core/world.h"
#include "common/lifelong/assigner.h"
#include "common/lifelong/order.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

struct LifelongConfig {
  OrderStreamConfig stream;   // the seeded stream, used when `orders` is empty
  std::vector<Order> orders;  // given orders (a file), sorted by arrival
  std::string assigner = "nearest";
  bool collisions = true;  // false: the free-flow ceiling (drones pass through each other)
  // true: an idle drone AT a node that names a neighbour flies there (it is active on the way,
  // with that neighbour as its goal, and idle again on arrival), so it can make way for others.
  // false (the default, what rooms, replays and VectorEnv run): idle drones never move.
  bool idle_moves = false;
};

enum class OrderPhase : uint8_t { kIdle, kToPickup, kToDropoff };
const char* ToString(OrderPhase p);

// What happened to an order in a step (in drone order within a kind).
struct OrderEvent {
  enum class Kind : uint8_t { kAssigned, kPickedUp, kDelivered, kDropped };
  Kind kind = Kind::kAssigned;
  int order = -1;
  DroneId drone = kNoDrone;
  NodeId node = kNoNode;  // where the drone was
  bool operator==(const OrderEvent&) const = default;
};
const char* ToString(OrderEvent::Kind k);

struct LifelongStats {
  int64_t released = 0;  // orders whose arrival step has come
  int64_t assigned = 0;  // given to a drone (an order given back and given again counts twice)
  int64_t picked_up = 0;
  int64_t delivered = 0;
  int64_t late = 0;                // delivered after their deadline
  int64_t dropped = 0;             // lost with a crashed drone after pick-up
  std::vector<int> service_steps;  // per delivered order: arrival -> drop-off
  std::vector<int> wait_steps;     // per picked-up order: arrival -> pick-up
  int64_t drone_steps = 0;         // drones x steps
  int64_t idle_drone_steps = 0;    // of which the drone had no order
  int longest_stuck = 0;           // most consecutive steps a drone with an order stood still
  int64_t collisions = 0;
};

class LifelongRules final : public RuleSet {
 public:
  // config.rules must be kSkylane and config.vanish_at_goal false (drones stay in the world);
  // config.max_steps is the horizon. Throws std::invalid_argument otherwise.
  LifelongRules(std::shared_ptr<const ShortestPaths> paths, const WorldConfig& config,
                LifelongConfig lifelong);
  LifelongRules(const LifelongRules& other);
  LifelongRules& operator=(const LifelongRules&) = delete;

  std::unique_ptr<RuleSet> Clone() const override;
  RuleSetKind kind() const override { return RuleSetKind::kSkylane; }
  // The task's starts place the drones (idle); its goals are ignored. The orders are the given
  // ones, or the stream's for steps 0 .. max_steps-1. Orders arriving at step 0 are assigned.
  void Reset(const Task& task, EpisodeState* state) override;
  StepResult Step(const std::vector<NodeId>& actions, EpisodeState* state) override;
  void LegalActions(const EpisodeState& state, DroneId i, std::vector<NodeId>* out) const override;
  bool Occupies(const DroneState& d, NodeId n) const override;

  const std::vector<Order>& orders() const { return orders_; }
  OrderPhase phase(DroneId i) const { return phase_[i]; }
  int order_of(DroneId i) const { return order_of_[i]; }             // -1 when idle
  const std::deque<int>& waiting() const { return waiting_; }        // released, not yet assigned
  const std::vector<OrderEvent>& events() const { return events_; }  // of the last Reset/Step
  const LifelongStats& stats() const { return stats_; }
  // Orders delivered late, plus released ones still open past their deadline at `step`.
  int64_t DeadlineMisses(int step) const;
  const LifelongConfig& config() const { return lifelong_; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  WorldConfig config_;
  LifelongConfig lifelong_;
  SkylaneRules inner_;
  std::unique_ptr<Assigner> assigner_;
  std::vector<Order> orders_;
  size_t next_release_ = 0;
  std::deque<int> waiting_;
  std::vector<OrderPhase> phase_;
  std::vector<int> order_of_;
  std::vector<int> still_;       // consecutive steps standing still with an order
  std::vector<int> picked_at_;   // per order: pick-up step, -1 before
  std::vector<char> delivered_;  // per order
  std::vector<OrderEvent> events_;
  LifelongStats stats_;

  void ReleaseAndAssign(EpisodeState* state);
  // Drone i, AT its order's pick-up at `step`: picked up, on to the drop-off.
  void PickUp(DroneId i, int step, DroneState* d);
};

// The lifelong state of a world in lifelong mode; nullptr otherwise.
const LifelongRules* LifelongOf(const World& world);

// A world in lifelong mode on `paths`' graph (config.vanish_at_goal is set false).
World MakeLifelongWorld(std::shared_ptr<const ShortestPaths> paths, WorldConfig config,
                        LifelongConfig lifelong);

}  // namespace skylane
