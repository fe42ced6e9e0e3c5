#include "common/core/world.h"

#include <algorithm>
#include <stdexcept>

#include "common/core/skylane_rules.h"

namespace skylane {

namespace {

std::unique_ptr<RuleSet> SkylaneRulesFor(const std::shared_ptr<const Graph>& graph,
                                         const WorldConfig& config) {
  if (!graph) throw std::invalid_argument("World needs a graph");
  CheckWorldConfig(config);
  if (config.rules != RuleSetKind::kSkylane) {
    throw std::invalid_argument(std::string("a world under ") + ToString(config.rules) +
                                " rules is built by MakeWorld (common/drp/world_factory.h)");
  }
  return std::make_unique<SkylaneRules>(graph, config);
}

}  // namespace

World::World(std::shared_ptr<const Graph> graph, WorldConfig config)
    : graph_(graph), config_(config), rules_(SkylaneRulesFor(graph, config)) {}

World::World(std::shared_ptr<const Graph> graph, WorldConfig config, std::unique_ptr<RuleSet> rules)
    : graph_(std::move(graph)), config_(config), rules_(std::move(rules)) {
  if (!graph_) throw std::invalid_argument("World needs a graph");
  if (!rules_) throw std::invalid_argument("World needs a rule set");
  CheckWorldConfig(config_);
  if (rules_->kind() != config_.rules) {
    throw std::invalid_argument(std::string("World: config.rules is ") + ToString(config_.rules) +
                                " but the rule set is " + ToString(rules_->kind()));
  }
}

World::World(const World& other)
    : graph_(other.graph_),
      config_(other.config_),
      rules_(other.rules_->Clone()),
      state_(other.state_) {}

World& World::operator=(const World& other) {
  if (this != &other) {
    graph_ = other.graph_;
    config_ = other.config_;
    rules_ = other.rules_->Clone();
    state_ = other.state_;
  }
  return *this;
}

void World::Reset(const Task& task) { rules_->Reset(task, &state_); }

void World::Reset(const std::vector<DroneState>& drones, int step) {
  rules_->ResetFrom(drones, step, &state_);
}

StepResult World::Step(const std::vector<NodeId>& actions) {
  if (state_.done) {
    throw std::logic_error("World::Step called after the episode ended; call Reset");
  }
  if (static_cast<int>(actions.size()) != NumDrones()) {
    throw std::invalid_argument("World::Step needs " + std::to_string(NumDrones()) +
                                " actions, got " + std::to_string(actions.size()));
  }
  return rules_->Step(actions, &state_);
}

int World::NumActive() const {
  return static_cast<int>(std::count_if(state_.drones.begin(), state_.drones.end(),
                                        [](const DroneState& d) { return d.Active(); }));
}

int World::team_cost() const {
  int c = 0;
  for (const auto& d : state_.drones) c += d.cost;
  return c;
}

int World::arrived() const {
  return static_cast<int>(
      std::count_if(state_.drones.begin(), state_.drones.end(),
                    [](const DroneState& d) { return d.status == DroneStatus::kArrived; }));
}

void RuleSet::ResetFrom(const std::vector<DroneState>&, int, EpisodeState*) {
  throw std::logic_error(std::string("World::Reset(drones, step): not under ") + ToString(kind()) +
                         " rules");
}

}  // namespace skylane
