#include "common/policy/episode_runner.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "common/core/rules.h"

namespace skylane {

EpisodeStats RunEpisode(World& world, const Task& task, std::span<Policy* const> policies,
                        const EpisodeOptions& options) {
  if (static_cast<int>(policies.size()) != task.NumDrones()) {
    throw std::invalid_argument("RunEpisode: " + std::to_string(task.NumDrones()) + " drones but " +
                                std::to_string(policies.size()) + " policies");
  }
  for (size_t i = 0; i < policies.size(); ++i) {
    if (!policies[i]) {
      throw std::invalid_argument("RunEpisode: no policy for drone " + std::to_string(i));
    }
  }
  world.Reset(task);
  if (options.recorder) options.recorder->Start(world);
  EpisodeStats stats;
  stats.drones = task.NumDrones();
  std::vector<NodeId> actions(task.NumDrones());
  while (!world.done()) {
    for (DroneId i = 0; i < task.NumDrones(); ++i) {
      const DroneState& d = world.drones()[i];
      // Drones that cannot act (on an edge, arrived, crashed) are not asked.
      actions[i] =
          (d.Active() && !d.pos.OnEdge()) ? policies[i]->Act(Observe(world, i)) : IdleAction(d);
    }
    const StepResult r = world.Step(actions);
    stats.team_reward += r.team_reward;
    stats.collisions += r.collisions;
    if (options.recorder) options.recorder->Record(world);
    if (options.on_step) options.on_step(world, actions, r);
  }
  stats.arrived = world.arrived();
  stats.team_cost = world.team_cost();
  for (const DroneState& d : world.drones()) {
    stats.charged_cost += d.status == DroneStatus::kArrived ? d.cost : world.config().max_steps;
  }
  stats.collision = stats.collisions > 0;
  stats.truncated = world.truncated();
  stats.steps = world.step();
  return stats;
}

void MetricsAccumulator::Add(const EpisodeStats& s) {
  ++episodes_;
  drones_ += s.drones;
  max_drones_ = std::max(max_drones_, s.drones);
  arrived_ += s.arrived;
  charged_ += s.charged_cost;
  if (s.AllArrived()) {
    ++all_arrived_;
    cost_all_arrived_ += s.team_cost;
  }
  // one outcome per episode, in the order of EvalMetrics' comment
  if (s.unsolved) {
    ++unsolved_;
  } else if (s.collision) {
    ++collisions_;
  } else if (s.AllArrived()) {
    ++clean_arrivals_;
  } else {
    ++deadlocks_;  // flown, no collision, a drone short: the step limit ran out (Deadlock())
  }
  steps_ += s.steps;
}

EvalMetrics MetricsAccumulator::Summary() const {
  EvalMetrics m;
  m.episodes = episodes_;
  m.drone_episodes = drones_;
  m.max_drones = max_drones_;
  m.arrived = arrived_;
  m.all_arrived_episodes = all_arrived_;
  if (drones_ > 0) m.goal_rate = static_cast<double>(arrived_) / drones_;
  if (all_arrived_ > 0) m.mean_team_cost = static_cast<double>(cost_all_arrived_) / all_arrived_;
  if (episodes_ > 0) {
    const double n = episodes_;
    m.mean_charged_cost = static_cast<double>(charged_) / n;
    m.collision_rate = collisions_ / n;
    m.deadlock_rate = deadlocks_ / n;
    m.all_arrived_rate = clean_arrivals_ / n;
    m.unsolved_rate = unsolved_ / n;
    m.mean_steps = static_cast<double>(steps_) / episodes_;
  }
  return m;
}

}  // namespace skylane
