// The world: an environment with Reset(task) and Step(joint action) -> StepResult, under one of
// two rule sets (skylane's discrete edge steps, docs/WORLD.md, or the DRP environment's
// continuous motion, docs/DRP.md).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/core/drp_episode.h"
#include "common/core/graph.h"
#include "common/core/task.h"
#include "common/core/types.h"

namespace skylane {

enum class DroneStatus : uint8_t { kActive, kArrived, kCrashed };
enum class CollisionMode : uint8_t { kEndEpisode, kRemoveDrones };

const char* ToString(DroneStatus s);
const char* ToString(CollisionMode m);
CollisionMode ParseCollisionMode(const std::string& text);  // "end_episode" | "remove_drones"

// Where a drone is: AT `node` (next == kNoNode), or ON the edge node->next having flown
// `progress` of its `edge_steps` steps (1 <= progress < edge_steps).
struct Position {
  NodeId node = kNoNode;
  NodeId next = kNoNode;
  int progress = 0;
  int edge_steps = 0;
  bool OnEdge() const { return next != kNoNode; }
  bool operator==(const Position&) const = default;
};

struct DroneState {
  Position pos;
  DroneStatus status = DroneStatus::kActive;
  NodeId start = kNoNode;
  NodeId goal = kNoNode;
  int cost = 0;  // steps this drone has been active so far
  bool Active() const { return status == DroneStatus::kActive; }
};

// Which rules the world enforces: skylane's (docs/WORLD.md) or the DRP environment's
// (docs/DRP.md: continuous positions, a distance collision rule, drones pinned at their goal).
enum class RuleSet : uint8_t { kSkylane, kDrp };
const char* ToString(RuleSet r);
RuleSet ParseRuleSet(const std::string& text);  // "skylane" | "drp"

struct WorldConfig {
  bool vanish_at_goal = true;  // skylane rules only (DRP drones stay at their goal)
  CollisionMode on_collision = CollisionMode::kEndEpisode;  // skylane rules only
  int max_steps = 100;  // both rule sets (under DRP rules it replaces drp.time_limit)
  RuleSet rules = RuleSet::kSkylane;
  DrpConfig drp;  // DRP rules only: speed, collision mode, reward table
};

enum class EventType : uint8_t {
  kArrived,          // drone reached its goal (node)
  kVertexCollision,  // drone and other ended the step AT the same node (node)
  kEdgeCollision,    // drone flew node->node2 while other flew node2->node this step
  kInvalidAction,    // out-of-range node id (the drone waited); node = the raw action
};
const char* ToString(EventType t);

struct Event {
  EventType type = EventType::kArrived;
  DroneId drone = kNoDrone;
  DroneId other = kNoDrone;
  NodeId node = kNoNode;
  NodeId node2 = kNoNode;
  bool operator==(const Event&) const = default;
};

struct StepResult {
  int step = 0;                 // number of steps taken so far (1 after the first Step)
  double team_reward = 0.0;     // -(active drones) + arrivals - collisions
  std::vector<double> rewards;  // per drone: -1 if active, +1 on arrival, -1 per collision
  std::vector<Event> events;    // in a deterministic order
  int collisions = 0;           // collision pairs this step
  bool terminated = false;      // all drones arrived, or a collision ended the episode
  bool truncated = false;       // max_steps reached without termination
};

class World {
 public:
  World(std::shared_ptr<const Graph> graph, WorldConfig config = {});

  // Starts an episode; throws std::invalid_argument when the task is invalid for this map.
  // The number of drones may differ from the previous episode.
  void Reset(const Task& task);
  // Starts from a mid-episode state instead: these drones (their starts and goals make the task)
  // at step `step`, not done, no collision counted (a lookahead from an observation). Skylane
  // rules only: throws std::logic_error under DRP rules, std::invalid_argument on a drone
  // outside the map.
  void Reset(const std::vector<DroneState>& drones, int step);
  // One simultaneous move of every drone. actions[i] is the target node of drone i; ignored for
  // drones on edges or not active. Throws std::logic_error after the episode is done and
  // std::invalid_argument when actions.size() != NumDrones().
  StepResult Step(const std::vector<NodeId>& actions);

  const Graph& graph() const { return *graph_; }
  const std::shared_ptr<const Graph>& graph_ptr() const { return graph_; }
  const WorldConfig& config() const { return config_; }
  const Task& task() const { return task_; }
  const std::vector<DroneState>& drones() const { return drones_; }
  int NumDrones() const { return static_cast<int>(drones_.size()); }
  int NumActive() const;
  int step() const { return step_; }
  bool done() const { return done_; }
  bool terminated() const { return terminated_; }
  bool truncated() const { return truncated_; }
  int team_cost() const;  // sum of per-drone costs so far
  int arrived() const;    // drones that reached their goal
  int total_collisions() const { return total_collisions_; }
  // True when a drone occupies (blocks) a node: active and AT it (vanished drones block nothing).
  bool Occupies(const DroneState& d, NodeId n) const;
  // Under DRP rules, the continuous episode (positions, observations, info); else nullptr. The
  // drones() of a DRP world mirror it: AT `at`, or on the edge start -> target; arrived once
  // reached; cost = steps until the first arrival.
  const DrpEpisode* drp() const { return drp_ ? &*drp_ : nullptr; }

 private:
  std::shared_ptr<const Graph> graph_;
  WorldConfig config_;
  Task task_;
  std::vector<DroneState> drones_;
  int step_ = 0;
  bool done_ = true;
  bool terminated_ = false;
  bool truncated_ = false;
  int total_collisions_ = 0;
  std::optional<DrpEpisode> drp_;  // engaged under DRP rules

  StepResult StepDrp(const std::vector<NodeId>& actions);
  void MirrorDrp();
};

}  // namespace skylane
