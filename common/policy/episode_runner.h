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
  int arrived = 0;           // drones that reached their goal
  int team_cost = 0;         // sum over drones of the steps they were active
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

struct EvalMetrics {
  int episodes = 0;
  int drones = 0;   // drones over all episodes
  int arrived = 0;  // drones that arrived over all episodes
  int all_arrived_episodes = 0;
  double goal_rate = 0.0;       // arrived / drones
  double mean_team_cost = 0.0;  // over episodes where every drone arrived (0 when none)
  double collision_rate = 0.0;  // episodes with a collision / episodes
  double deadlock_rate = 0.0;   // episodes truncated without a collision / episodes
  double mean_steps = 0.0;
};

class MetricsAccumulator {
 public:
  void Add(const EpisodeStats& stats);
  EvalMetrics Summary() const;
  int episodes() const { return episodes_; }

 private:
  int episodes_ = 0;
  int drones_ = 0;
  int arrived_ = 0;
  int all_arrived_ = 0;
  long long cost_all_arrived_ = 0;
  int collisions_ = 0;
  int deadlocks_ = 0;
  long long steps_ = 0;
};

}  // namespace skylane
