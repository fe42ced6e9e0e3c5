// The DRP rule set: the authors' drp_env rules (continuous positions, distance collisions).
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/graph.h"
#include "common/core/types.h"
#include "common/drp/python_dist.h"

namespace skylane {

// What a DRP collision does: end the episode (the challenge's mode) or reject the step's moves.
enum class DrpCollision : uint8_t { kTerminated, kBounceback };
const char* ToString(DrpCollision c);
DrpCollision ParseDrpCollision(const std::string& text);  // "terminated" | "bounceback"

// The reward table; a reward is the entry times the speed, except `goal` (paid as is).
struct DrpRewards {
  double goal = 100.0;
  double collision = -10.0;
  double wait = -10.0;
  double move = -1.0;
};

// The one source of the DRP defaults (the challenge's settings): every tool, the server's DRP
// rooms and the DRP solvers take theirs from here.
struct DrpConfig {
  double speed = 5.0;  // distance flown per step
  DrpCollision collision = DrpCollision::kTerminated;
  DrpRewards rewards;
  int time_limit = 100;  // the episode ends after this many steps
};

// Which case of the reference's rewards paid a drone in the last step (the Python drop-in gives
// each the type the reference's does: r_goal's, int 0 when parked, the others times the speed).
enum class DrpRewardKind : uint8_t { kCollision, kGoal, kParked, kWait, kMove };

// How a DRP episode ended (the reference's log), decided by its last step alone: still running;
// `goal` when that step's info.goal holds; else `collision` when that step collided; else the
// step limit (a bounceback episode whose collisions stopped before the limit is `timeup`).
enum class DrpOutcome : uint8_t { kRunning, kGoal, kCollision, kTimeup };
const char* ToString(DrpOutcome o);

// The collision distance: two drones collide when their points are closer than this. The
// reference compares with the literal 5 (EE_map.collision_detect), whatever the speed.
constexpr double kDrpCollisionDistance = 5.0;

// One drone of a DRP episode, in the reference's own state variables. Its point (x, y) decides
// what it may do: AT node `at` (the lowest id whose coordinates equal the point bit for bit, as
// the reference's str() comparison does) or, when at == kNoNode, on its way to current_goal.
// Where it *is* for the observation and get_pos_list is the one-hot position (`hot_*`) instead,
// which only moves write: the two disagree after a 5-unit move that rounding lands on a node.
struct DrpDrone {
  double x = 0.0;
  double y = 0.0;
  NodeId at = kNoNode;
  NodeId start = kNoNode;         // the reference's current_start: the node of its last arrival
  NodeId target = kNoNode;        // the node it last flew toward (its start after an arrival)
  NodeId current_goal = kNoNode;  // the reference's current_goal; kNoNode for its None
  NodeId goal = kNoNode;
  bool reached = false;   // has earned the goal reward (flew onto its goal)
  bool done = false;      // the per-drone done flag (cleared by a bounceback collision)
  int arrival_step = 0;   // step of its first arrival at the goal, 0 before
  double wait = 0.0;      // steps it waited (info "wait")
  double distance = 0.0;  // distance flown, including rejected moves (info "distance_from_start")
  // The position half of its one-hot as the reference writes it: after an arrival (and at reset)
  // 1 at hot_node[0]; after a move that did not arrive, zeros, then r at the target
  // (hot_node[0]) and then 1 - r at current_start (hot_node[1]; when that is the target too the
  // second write wins: hot_node[0] holds 1 - r and hot_node[1] is kNoNode).
  NodeId hot_node[2] = {kNoNode, kNoNode};
  double hot_value[2] = {0.0, 0.0};
};

// A drone's place as get_pos_list() reports it: a node, or an edge {min, max} with its ends.
struct DrpPlace {
  bool on_edge = false;
  NodeId node = kNoNode;                      // when !on_edge
  NodeId edge_a = kNoNode, edge_b = kNoNode;  // the edge, ascending ids, when on_edge
  NodeId current_start = kNoNode, current_goal = kNoNode;
};

// The DRP rules' distance: Python's math.sqrt((ax - bx)**2 + (ay - by)**2), operation for
// operation (two drones collide when it is below the speed).
inline double DrpDistance(double ax, double ay, double bx, double by) {
  const double dx = ax - bx;
  const double dy = ay - by;
  return std::sqrt(dx * dx + dy * dy);
}

// The DRP collision rule, the one source of it (the episode, the planner, its space-time places
// and the optimal solver): two points collide when math.dist says they are closer than 5.
// The squared distance decides all but a hair-thin band around 25 (sqrt is monotonic).
inline bool DrpCollide(double ax, double ay, double bx, double by) {
  constexpr double kR = kDrpCollisionDistance;
  const double dx = ax - bx, dy = ay - by;
  const double s = dx * dx + dy * dy;
  if (s < kR * kR * (1 - 1e-9)) return true;
  if (s > kR * kR * (1 + 1e-9)) return false;
  return PythonDist(ax, ay, bx, by) < kR;
}

// One step of DRP flight from (x, y) toward (tx, ty): the target itself when it is within
// `speed` (an arrival), else `speed` units toward it, each coordinate rounded as the reference
// rounds its numpy float64 values (NumpyRound2, applied twice as the reference does). Returns
// true on an arrival.
bool DrpMove(double x, double y, double tx, double ty, double speed, double* nx, double* ny);

// A DRP episode on a graph whose nodes carry the DRP coordinates (see common/drp/drp_map.h).
// Step() does not allocate; observations and places are computed on demand.
class DrpEpisode {
 public:
  DrpEpisode(std::shared_ptr<const Graph> graph, DrpConfig config);

  // Throws std::invalid_argument on sizes that differ or ids that are not nodes.
  void Reset(const std::vector<NodeId>& starts, const std::vector<NodeId>& goals);
  // One simultaneous step; actions[i] is drone i's chosen node (unavailable ones wait). Throws
  // std::logic_error once the episode is done.
  void Step(const NodeId* actions);

  // The available actions of drone i (its node and neighbours, the edge's end, or its goal).
  void AvailActions(DroneId i, std::vector<NodeId>* out) const;
  bool IsAvailable(DroneId i, NodeId action) const;
  // Drone i's onehot_fov observation, 2|V| numbers, written to out (resized).
  void Observation(DroneId i, std::vector<double>* out) const;
  // The non-zero entries of drone i's one-hot position, ascending node ids; returns how many
  // (1: get_pos_list says it is at that node; otherwise on the edge of the entries).
  int PositionEntries(DroneId i, NodeId node[2], double value[2]) const;
  DrpPlace Place(DroneId i) const;

  const Graph& graph() const { return *graph_; }
  const std::shared_ptr<const Graph>& graph_ptr() const { return graph_; }
  const DrpConfig& config() const { return config_; }
  int NumDrones() const { return static_cast<int>(drones_.size()); }
  const std::vector<DrpDrone>& drones() const { return drones_; }
  const std::vector<double>& rewards() const { return rewards_; }  // of the last step
  const std::vector<DrpRewardKind>& reward_kinds() const { return reward_kinds_; }
  int step() const { return step_; }
  bool done() const { return done_; }
  bool collided() const { return collided_; }  // in the last step
  bool timeup() const { return timeup_; }      // the last step hit the time limit
  bool AllReached() const { return reached_count_ == NumDrones(); }
  // The reference's info["goal"] of the last step: no collision and every done flag set by an
  // arrival (not by the step limit). A bounceback collision clears the flags of drones parked at
  // their goal for good, so after one of those this never holds again, even with all at goal.
  bool goal() const { return goal_; }
  // Drone i is pinned at its goal (its only action is its goal, anything else waits): its point
  // equals its goal's coordinates. Also a drone placed there at reset, which has not "arrived":
  // no +100, no done flag; it earns 0 per step, as a parked drone does.
  bool Pinned(DroneId i) const;
  int collisions() const { return collision_steps_; }  // steps with a collision so far
  DrpOutcome outcome() const;
  // The node whose coordinates are (x, y) bit for bit (-0.0 is not 0.0, as for the reference's
  // str() comparison), the lowest id; kNoNode when none.
  NodeId NodeAt(double x, double y) const;

 private:
  std::shared_ptr<const Graph> graph_;
  DrpConfig config_;
  std::vector<NodeId> canonical_;  // canonical_[v] = lowest id with v's coordinates
  std::vector<NodeId> table_;      // open-addressing coordinate table (kNoNode = empty)
  uint64_t table_mask_ = 0;
  std::vector<DrpDrone> drones_;
  std::vector<double> rewards_;
  std::vector<DrpRewardKind> reward_kinds_;
  // Per-step scratch (sized at Reset).
  std::vector<double> new_x_, new_y_, dist_;
  std::vector<NodeId> moving_to_;  // kNoNode: waits
  std::vector<uint8_t> arrives_;
  int step_ = 0;
  int reached_count_ = 0;
  int collision_steps_ = 0;
  bool done_ = true;
  bool goal_ = false;
  bool collided_ = false;
  bool timeup_ = false;
};

}  // namespace skylane
