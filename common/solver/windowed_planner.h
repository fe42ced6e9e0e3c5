// The windowed planner of lifelong mode (RHCR-style): prioritised safe-interval plans of every
// drone's next `window` steps, refreshed every `replan` steps and whenever a goal changes, with
// idle drones making way, under a per-step planning budget; the fleet rule takes over when it runs
// out.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/core/world.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/fleet_step.h"

namespace skylane {

// The order busy drones are planned in (each plans around those before it).
enum class WindowedPriority : uint8_t {
  kOldestOrder,  // the drone whose order was assigned first, first (FIFO; ties: lower id)
  kNearestGoal,  // fewer remaining shortest-path steps first (the fleet rule's order)
};

struct WindowedOptions {
  // each drone's plan is searched this many steps ahead (to its goal when that is nearer); where
  // a plan ends the drone waits, and it ends only where the drone can wait for ever, so a plan
  // stays collision-free until it is replaced
  int window = 60;
  int replan = 10;  // full replan at least every this many steps (1 <= replan <= window)
  // CPU time (the calling thread's) one step may spend deciding; 0: no CPU limit. The search
  // stops early enough to leave the most the rest of a step (the one-step check, the fleet rule)
  // has cost so far, but at most a quarter of the budget; checked every kBudgetCheckEvery
  // expansions. A step can therefore overrun by one such slice, or by what the rest costs beyond
  // that reserve.
  double step_budget_ms = 500.0;
  // search expansions one step may spend; 0: no limit. Unlike the CPU budget it does not depend
  // on the machine's load, so runs under it are reproducible on any machine.
  int64_t step_budget_expansions = 0;
  WindowedPriority priority = WindowedPriority::kOldestOrder;
  int restarts = 8;  // priority orders tried after the first when a drone finds no plan
  // idle drones move off planned paths (the world must let them: LifelongConfig::idle_moves);
  // false: idle drones are fixed obstacles
  bool make_way = true;
  int64_t max_expansions_per_drone = 20000;
};

// How the steps were decided, and what planning cost.
struct WindowedStats {
  int64_t steps = 0;
  int64_t steps_on_plan = 0;        // on a plan made this step, or a still valid one not due
  int64_t steps_on_last_plan = 0;   // a replan was due but failed: the last valid plan flew on
  int64_t steps_on_fleet_rule = 0;  // no valid plan: the fleet rule decided the step
  int64_t replans = 0;              // full replans attempted
  int64_t partial_replans = 0;      // replans of the drones whose goal changed only
  int64_t plans = 0;                // replans (either kind) that produced a plan
  int64_t budget_exhausted = 0;     // replans stopped by the step budget
  int64_t infeasible = 0;           // full replans where every priority order left a drone stuck
  int64_t unsafe = 0;               // planned steps refused by the one-step collision check
  int64_t restarts = 0;             // priority orders retried
  int64_t expansions = 0;           // search states expanded
};

class WindowedPlanner {
 public:
  static constexpr int kBudgetCheckEvery = 64;  // expansions between CPU-time checks

  // The fleet rule (with idle drones yielding when make_way is on) decides the steps without a
  // valid plan.
  WindowedPlanner(std::shared_ptr<const ShortestPaths> paths, WindowedOptions options);

  void Reset();  // before an episode
  // The joint action of this step of a world under skylane's rules with vanish_at_goal false
  // (lifelong mode): idle drones are the arrived ones.
  void Act(const World& world, std::vector<NodeId>* actions);

  const WindowedStats& stats() const { return stats_; }
  const WindowedOptions& options() const { return options_; }
  // The current plan: paths[i].states[j] is drone i's position at step plan_start() + j (a path
  // ends AT a node, where the drone stays); empty before the first plan.
  const std::vector<TimedPath>& plan() const { return plan_; }
  int plan_start() const { return plan_start_; }
  bool has_plan() const { return has_plan_; }

 private:
  enum class Outcome : uint8_t { kPlanned, kBudget, kInfeasible };
  struct Interval {
    int lo;
    int hi;
  };
  struct State {
    NodeId v;
    int lo, hi;  // the safe interval of v the state is in
    int g;       // arrival time (earliest known)
    int depart;  // when it left the parent's node (== g for a wait in place)
    int parent;
  };
  struct Open {
    int f, g, index;
  };

  Outcome FullReplan(const std::vector<DroneState>& drones, int t);
  Outcome PartialReplan(const std::vector<DroneState>& drones, int t,
                        const std::vector<int>& changed);
  // Plans drone i from its current state into *out with the table as it is; the window ends at
  // `wend` (relative time). kInfeasible when it has no path.
  Outcome PlanDrone(const DroneState& d, bool idle, int wend, TimedPath* out, int* park_until);
  // The search: a busy drone to its goal or the window's end; an idle one to the nearest node
  // where it can wait out the window (avoid_goals: not a busy drone's goal).
  Outcome Search(const DroneState& d, bool idle, bool avoid_goals, int wend, TimedPath* out,
                 int* park_until);
  void CountGoals(const std::vector<DroneState>& drones);  // goal_count_ of the busy drones
  bool OutOfBudget();
  void HoldStart(const DroneState& d);     // reserves a drone's start until it is planned
  void ReleaseStart(const DroneState& d);  // ... and takes that hold back
  void ClearTable();
  void AddBusy(NodeId v, Interval b);
  void RemoveBusy(NodeId v, Interval b);
  // Reserves states[from..] (times shifted by -from); the last node stays busy until park_until
  // (relative, >= the last time).
  void ReservePath(const TimedPath& p, int from, int park_until);
  int EarliestDeparture(NodeId from, NodeId to, int k, int lo, int hi) const;
  int FlightIndex(NodeId from, NodeId to) const;
  bool Followed(const std::vector<DroneState>& drones, int t) const;
  NodeId GoalKey(const DroneState& d) const;
  int PriorityKey(const DroneState& d,
                  int i) const;  // smaller plans first  // kNoNode for an idle drone
  void PlanActions(const std::vector<DroneState>& drones, int t,
                   std::vector<NodeId>* actions) const;

  std::shared_ptr<const ShortestPaths> paths_;
  WindowedOptions options_;
  FleetStep fleet_;
  WindowedStats stats_;

  std::vector<TimedPath> plan_;
  std::vector<int> park_until_;  // absolute step until which each plan's last node is held
  int plan_start_ = 0;
  int full_plan_start_ = 0;  // when the last full replan was made (the window counts from it)
  bool has_plan_ = false;
  std::vector<NodeId> goal_key_;  // per drone at the last plan
  std::vector<int> assigned_at_;  // per drone: the step its current order began (priority)
  std::vector<NodeId> last_key_;  // per drone: GoalKey at the last step

  // per-step budget
  double cpu0_ = 0.0;
  int64_t step_expansions_ = 0;
  bool budget_out_ = false;
  double reserve_ms_ = 0.0;  // the most the work after the search has cost in a step

  // the reservation table (relative times)
  std::vector<std::vector<Interval>> busy_;     // per node, sorted by lo, disjoint
  std::vector<std::vector<Interval>> flights_;  // per directed edge (2 e + direction): steps
  std::vector<NodeId> touched_nodes_;
  std::vector<int> touched_flights_;

  std::vector<int> goal_count_;  // per node: busy drones heading there
  std::vector<uint32_t> ban_;    // nodes the idle drone being planned may not wait at (== stamp)
  uint32_t ban_stamp_ = 0;
  bool ban_active_ = false;
  std::vector<NodeId> counted_goals_;

  // search scratch
  std::vector<State> states_;
  std::vector<Open> open_;
  std::vector<std::vector<std::pair<int, int>>> seen_;  // per node: (interval lo, best g)
  std::vector<NodeId> seen_touched_;
};

}  // namespace skylane
