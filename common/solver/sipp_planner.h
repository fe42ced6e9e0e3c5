// The fleet planner: prioritised planning with safe-interval path planning (SIPP) on multi-step
// edges, anytime.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/lns_neighbourhood.h"
#include "common/solver/safe_intervals.h"

namespace skylane {

struct PlannerOptions {
  bool vanish_at_goal = true;  // as WorldConfig::vanish_at_goal
  int horizon = 1000;          // no drone arrives later than this (the episode's step limit)
  // anytime: improve until the planning thread has used this much CPU time (a first plan is
  // always finished)
  double time_budget_ms = 1000.0;
  int max_iterations = 1000000;  // restarts + repairs after the first attempt (0 = only it)
  int patience = 200;  // once a plan exists, stop after this many iterations without a better one
  bool repair = true;  // large-neighbourhood repair once a plan exists (else restarts only)
  int neighbourhood = 16;  // drones replanned by one repair (adaptive: also 2x and 4x as many)
  // neighbourhood kinds a repair may draw (bit k: NeighbourhoodKind k; 0 = all) and whether the
  // draw adapts to the gains of each kind
  uint32_t neighbourhood_kinds = 0;
  bool adaptive = true;
  int64_t max_expansions_per_drone = 200000;  // one SIPP search gives up after this many
  uint64_t seed = 1;                          // priority orders and neighbourhoods
};

enum class PlannerStatus : uint8_t {
  kSolved,  // a collision-free plan (not necessarily optimal; optimal when cost == lower_bound)
  kLimit,   // no priority order found a plan within the budget
};
const char* ToString(PlannerStatus s);

struct PlannerResult {
  PlannerStatus status = PlannerStatus::kLimit;
  std::vector<TimedPath> paths;  // one per drone when solved
  int cost = 0;                  // team cost (sum of arrival times)
  int lower_bound = 0;           // sum over drones of the shortest-path steps
  int first_cost = 0;            // cost of the first plan found
  double first_ms = 0.0;         // when it was found (wall clock)
  double first_cpu_ms = 0.0;     // the same in CPU time of the planning thread
  double ms = 0.0;               // whole call (wall clock)
  double cpu_ms = 0.0;           // whole call (CPU time)
  int attempts = 0;              // priority orders tried from scratch (first + restarts)
  int repairs = 0;               // repair iterations
  int improvements = 0;          // iterations that lowered the cost
  // per NeighbourhoodKind: repairs drawn and the cost they removed
  std::array<int, kNumNeighbourhoodKinds> kind_repairs{};
  std::array<int, kNumNeighbourhoodKinds> kind_gain{};
  int64_t expansions = 0;  // SIPP states expanded over the call
  bool solved() const { return status == PlannerStatus::kSolved; }
};

// One drone's fastest path (minimum arrival time) among the reservations: A* over (node, safe
// interval) states with the heuristic d(., goal), earliest arrival per state. A drone waits only
// at nodes; reaching its goal ends the path (with parking, only in a safe interval that never
// ends). False when no path arrives by `horizon` or the expansion limit ran out.
bool PlanDroneSipp(const ShortestPaths& sp, const ReservationTable& table, NodeId start,
                   NodeId goal, bool park_at_goal, int horizon, int64_t max_expansions,
                   TimedPath* out, int64_t* expansions);

// PlanDroneSipp with its buffers kept from one search to the next (one per planning thread).
class SippSearch {
 public:
  explicit SippSearch(const ShortestPaths& sp);
  bool Plan(const ReservationTable& table, NodeId start, NodeId goal, bool park_at_goal,
            int horizon, int64_t max_expansions, TimedPath* out, int64_t* expansions);

 private:
  // AT node v somewhere in its safe interval [lo, hi], reached at time g (the earliest known),
  // having left the parent state's node at time depart.
  struct State {
    NodeId v = kNoNode;
    int lo = 0;
    int hi = 0;
    int g = 0;
    int depart = 0;
    int parent = -1;
  };
  struct Open {
    int f;
    int g;
    int index;
  };
  struct Seen {
    int lo;  // the safe interval's start
    int g;   // its earliest arrival so far
  };
  int* SeenG(NodeId v, int lo);  // the entry of (v, lo), nullptr when not seen
  void Reconstruct(int index, TimedPath* out);

  const ShortestPaths& sp_;
  std::vector<State> states_;
  std::vector<Open> open_;               // a binary heap
  std::vector<std::vector<Seen>> seen_;  // per node
  std::vector<NodeId> touched_;          // nodes with a non-empty seen_ list
  std::vector<int> chain_;
};

class SippPlanner {
 public:
  explicit SippPlanner(std::shared_ptr<const ShortestPaths> paths, PlannerOptions options = {});
  // First the cheaper plan of two priority orders, by decreasing and by increasing shortest-path
  // length; when neither plans every drone, other priority orders until one does (alternately: the
  // drone that found no path moved to the front, and a random order); once a plan exists, repairs:
  // a neighbourhood of drones (delayed ones and random ones) is replanned in random order against
  // the others, kept when cheaper. Stops at the time budget, the iteration limit, after `patience`
  // iterations without improvement, or when the cost reaches the lower bound.
  PlannerResult Plan(const Task& task) const;
  const PlannerOptions& options() const { return options_; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  PlannerOptions options_;
};

}  // namespace skylane
