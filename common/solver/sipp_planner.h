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
  // Planning threads. 1: sequential. More: the first plan's two orders are planned side by side
  // and repairs run in deterministic rounds (SippPlanner::Plan); time_budget_ms is then the CPU
  // time of all planning threads together (total, not per thread).
  int threads = 1;
  // Parallel repair: SIPP expansions each thread spends in one round (its last repair finishes).
  int64_t round_expansions = 20000;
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
  double first_cpu_ms = 0.0;     // the same in CPU time (of all planning threads)
  double ms = 0.0;               // whole call (wall clock)
  double cpu_ms = 0.0;           // whole call (CPU time of all planning threads)
  int threads = 1;               // planning threads used
  int rounds = 0;                // parallel repair rounds (threads > 1)
  int merged = 0;                // threads' round results merged into the plan (threads > 1)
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
  // iterations without improvement, or when the cost reaches the lower bound. The increasing
  // order is skipped when the decreasing one planned every drone and used more than half the
  // budget.
  // With options.threads > 1: the two first orders run side by side (so always both), then
  // repair rounds: every thread repairs its own copy of the plan with its own random stream for
  // round_expansions SIPP expansions, then the threads' kept repairs are merged into the plan in
  // thread order (a thread's changed paths are taken when they touch no drone merged before in
  // the round and conflict with no reservation) and every copy is brought up to the merged plan.
  // The result depends on the seed and the thread count, not on timing, except where the CPU
  // budget (checked between rounds) stops it.
  PlannerResult Plan(const Task& task) const;
  const PlannerOptions& options() const { return options_; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  PlannerOptions options_;
};

}  // namespace skylane
