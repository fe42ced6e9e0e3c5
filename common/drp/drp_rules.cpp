#include "common/drp/drp_rules.h"

#include <stdexcept>

#include "common/core/rules.h"

namespace skylane {

namespace {

DrpConfig WithTimeLimit(DrpConfig drp, const WorldConfig& config) {
  CheckWorldConfig(config);
  drp.time_limit = config.max_steps;
  return drp;
}

}  // namespace

DrpRules::DrpRules(std::shared_ptr<const Graph> graph, const WorldConfig& config, DrpConfig drp)
    : config_(config), episode_(std::move(graph), WithTimeLimit(drp, config)) {
  if (config_.rules != RuleSetKind::kDrp) {
    throw std::invalid_argument(std::string("DrpRules built with rules = ") +
                                ToString(config_.rules));
  }
}

std::unique_ptr<RuleSet> DrpRules::Clone() const { return std::make_unique<DrpRules>(*this); }

void DrpRules::Mirror(EpisodeState* state) const {
  const auto& drp = episode_.drones();
  for (size_t i = 0; i < drp.size(); ++i) {
    const DrpDrone& d = drp[i];
    DroneState& s = state->drones[i];
    s.pos = d.at != kNoNode ? Position{d.at, kNoNode, 0, 0} : Position{d.start, d.target, 0, 0};
    if (d.reached) s.status = DroneStatus::kArrived;
  }
}

void DrpRules::Reset(const Task& task, EpisodeState* state) {
  episode_.Reset(task.starts, task.goals);  // throws std::invalid_argument on a bad task
  EpisodeState& s = *state;
  s.task = task;
  s.drones.assign(task.NumDrones(), DroneState{});
  for (int i = 0; i < task.NumDrones(); ++i) {
    s.drones[i].start = task.starts[i];
    s.drones[i].goal = task.goals[i];
  }
  Mirror(state);
  s.step = 0;
  s.total_collisions = 0;
  s.terminated = task.NumDrones() == 0;
  s.truncated = false;
  s.done = s.terminated;
}

StepResult DrpRules::Step(const std::vector<NodeId>& actions, EpisodeState* state) {
  EpisodeState& s = *state;
  const int n = static_cast<int>(s.drones.size());
  // Not yet reached: a step of cost (the challenge's score is the arrival step).
  for (auto& d : s.drones) {
    if (d.Active()) ++d.cost;
  }
  episode_.Step(actions.data());
  s.step = episode_.step();
  StepResult result;
  result.step = s.step;
  result.rewards = episode_.rewards();
  for (double r : result.rewards) result.team_reward += r;
  for (DroneId i = 0; i < n; ++i) {
    if (episode_.drones()[i].arrival_step == s.step) {
      result.events.push_back(Event{EventType::kArrived, i, kNoDrone, s.drones[i].goal, kNoNode});
    }
  }
  result.collisions = episode_.collided() ? 1 : 0;
  s.total_collisions += result.collisions;
  Mirror(state);
  s.done = episode_.done();
  if (s.done) {
    const bool collision_ends =
        episode_.collided() && episode_.config().collision == DrpCollision::kTerminated;
    s.terminated = episode_.goal() || collision_ends;
    s.truncated = !s.terminated;
    if (collision_ends) {
      for (auto& d : s.drones) {
        if (d.Active()) d.status = DroneStatus::kCrashed;
      }
    }
  }
  result.terminated = s.terminated;
  result.truncated = s.truncated;
  return result;
}

void DrpRules::LegalActions(const EpisodeState&, DroneId i, std::vector<NodeId>* out) const {
  episode_.AvailActions(i, out);
}

bool DrpRules::Occupies(const DroneState& d, NodeId n) const {
  return OccupiesNode(d, n, config_.vanish_at_goal);
}

const DrpEpisode* DrpEpisodeOf(const World& world) {
  const auto* rules = dynamic_cast<const DrpRules*>(&world.rule_set());
  return rules != nullptr ? &rules->episode() : nullptr;
}

}  // namespace skylane
