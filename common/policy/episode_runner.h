// Runs one World episode with one Policy* per drone, and aggregates episode stats into metrics.
#pragma once

#include <functional>
#include <span>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/paths/path_checker.h"
#include "common/policy/policy.h"

namespace skylane {

struct EpisodeStats {
  int drones = 0;
  int arrived = 0;    // drones that reached their goal
  int team_cost = 0;  // sum over drones of the steps they were active
  // The DRP challenge's cost: an arrived drone counts its arrival time, every other drone
  // (crashed, still flying, or never started because the task was unsolved) the step limit.
  int charged_cost = 0;
  bool unsolved = false;     // the policy had no plan for the task: it was not flown
  bool collision = false;    // at least one collision happened
  int collisions = 0;        // collision pairs over the episode
  bool truncated = false;    // max_steps reached
  int steps = 0;             // steps taken
  double team_reward = 0.0;  // sum of the step team rewards
  bool AllArrived() const { return arrived == drones; }
  // A deadlock (or livelock): the limit ran out with no collision.
  bool Deadlock() const { return truncated && !collision; }
};

// Called after every step with the world (already stepped), the joint action and the result.
using StepObserver =
    std::function<void(const World& world, const std::vector<NodeId>& actions, const StepResult&)>;

struct EpisodeOptions {
  StepObserver on_step;              // optional
  PathRecorder* recorder = nullptr;  // optional: records every drone's timed path
};

// Resets `world` with `task` and steps it until done; policies[i] acts for drone i (every drone
// acts from Observe(world, i) of the same state, then all actions are applied at once).
// Throws std::invalid_argument when policies.size() != task.NumDrones() or one is null.
EpisodeStats RunEpisode(World& world, const Task& task, std::span<Policy* const> policies,
                        const EpisodeOptions& options = {});

// Every episode has exactly one outcome, taken in this order: unsolved (not flown), collision
// (at least one), all arrived (no collision), deadlock (the rest: the step limit ran out with no
// collision); the four outcome rates sum to 1 (docs/SEARCH.md section 4).
struct EvalMetrics {
  int episodes = 0;
  int drone_episodes = 0;          // drones summed over all episodes
  int max_drones = 0;              // the largest fleet of one episode
  int arrived = 0;                 // drones that arrived over all episodes
  int all_arrived_episodes = 0;    // every drone arrived (collisions or not): "complete" episodes
  double goal_rate = 0.0;          // arrived / drone_episodes
  double mean_team_cost = 0.0;     // over complete episodes (0 when none)
  double mean_charged_cost = 0.0;  // EpisodeStats::charged_cost over all episodes
  double collision_rate = 0.0;     // outcome: episodes with a collision / episodes
  double deadlock_rate = 0.0;      // outcome: flown, truncated without a collision / episodes
  double all_arrived_rate = 0.0;   // outcome: every drone arrived, no collision / episodes
  double unsolved_rate = 0.0;      // outcome: the policy had no plan, not flown / episodes
  double mean_steps = 0.0;
  double DronesPerEpisodeMean() const {
    return episodes > 0 ? static_cast<double>(drone_episodes) / episodes : 0.0;
  }
};

class MetricsAccumulator {
 public:
  void Add(const EpisodeStats& stats);
  EvalMetrics Summary() const;
  int episodes() const { return episodes_; }

 private:
  int episodes_ = 0;
  int drones_ = 0;
  int max_drones_ = 0;
  int arrived_ = 0;
  int all_arrived_ = 0;
  long long cost_all_arrived_ = 0;
  long long charged_ = 0;
  int collisions_ = 0;
  int deadlocks_ = 0;
  int clean_arrivals_ = 0;
  int unsolved_ = 0;
  long long steps_ = 0;
};

}  // namespace skylane
