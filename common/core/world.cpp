#include "common/core/world.h"

#include <algorithm>
#include <stdexcept>
#include <tuple>

#include "common/core/rules.h"

namespace skylane {

const char* ToString(DroneStatus s) {
  switch (s) {
    case DroneStatus::kActive:
      return "active";
    case DroneStatus::kArrived:
      return "arrived";
    case DroneStatus::kCrashed:
      return "crashed";
  }
  return "?";
}

const char* ToString(CollisionMode m) {
  return m == CollisionMode::kEndEpisode ? "end_episode" : "remove_drones";
}

CollisionMode ParseCollisionMode(const std::string& text) {
  if (text == "end_episode") return CollisionMode::kEndEpisode;
  if (text == "remove_drones") return CollisionMode::kRemoveDrones;
  throw std::invalid_argument("unknown collision mode '" + text +
                              "' (expected end_episode or remove_drones)");
}

const char* ToString(RuleSet r) { return r == RuleSet::kDrp ? "drp" : "skylane"; }

RuleSet ParseRuleSet(const std::string& text) {
  if (text == "skylane") return RuleSet::kSkylane;
  if (text == "drp") return RuleSet::kDrp;
  throw std::invalid_argument("unknown rule set '" + text + "' (expected skylane or drp)");
}

const char* ToString(EventType t) {
  switch (t) {
    case EventType::kArrived:
      return "arrived";
    case EventType::kVertexCollision:
      return "vertex_collision";
    case EventType::kEdgeCollision:
      return "edge_collision";
    case EventType::kInvalidAction:
      return "invalid_action";
  }
  return "?";
}

World::World(std::shared_ptr<const Graph> graph, WorldConfig config)
    : graph_(std::move(graph)), config_(config) {
  if (!graph_) throw std::invalid_argument("World needs a graph");
  if (config_.max_steps <= 0 || config_.max_steps > kMaxEpisodeSteps) {
    throw std::invalid_argument("max_steps must be > 0 and at most " +
                                std::to_string(kMaxEpisodeSteps) + ", got " +
                                std::to_string(config_.max_steps));
  }
  if (config_.rules == RuleSet::kDrp) {
    config_.drp.time_limit = config_.max_steps;
    drp_.emplace(graph_, config_.drp);
  }
}

void World::Reset(const std::vector<DroneState>& drones, int step) {
  if (drp_) throw std::logic_error("World::Reset(drones, step): not under DRP rules");
  const int n = graph_->NumNodes();
  for (const DroneState& d : drones) {
    if (d.pos.node < 0 || d.pos.node >= n || d.pos.next >= n || d.start < 0 || d.start >= n ||
        d.goal < 0 || d.goal >= n) {
      throw std::invalid_argument("World::Reset(drones, step): a drone outside the map");
    }
  }
  task_.starts.clear();
  task_.goals.clear();
  for (const DroneState& d : drones) {
    task_.starts.push_back(d.start);
    task_.goals.push_back(d.goal);
  }
  drones_ = drones;
  step_ = step;
  total_collisions_ = 0;
  terminated_ = false;
  truncated_ = false;
  done_ = false;
}

void World::Reset(const Task& task) {
  if (drp_) {
    drp_->Reset(task.starts, task.goals);  // throws std::invalid_argument on a bad task
    task_ = task;
    drones_.assign(task.NumDrones(), DroneState{});
    for (int i = 0; i < task.NumDrones(); ++i) {
      drones_[i].start = task.starts[i];
      drones_[i].goal = task.goals[i];
    }
    MirrorDrp();
    step_ = 0;
    total_collisions_ = 0;
    terminated_ = task.NumDrones() == 0;
    truncated_ = false;
    done_ = terminated_;
    return;
  }
  const std::string problem = ValidateTask(task, graph_->NumNodes());
  if (!problem.empty()) throw std::invalid_argument("invalid task: " + problem);
  task_ = task;
  drones_.assign(task.NumDrones(), DroneState{});
  for (int i = 0; i < task.NumDrones(); ++i) {
    drones_[i].pos = Position{task.starts[i], kNoNode, 0, 0};
    drones_[i].start = task.starts[i];
    drones_[i].goal = task.goals[i];
  }
  step_ = 0;
  total_collisions_ = 0;
  terminated_ = task.NumDrones() == 0;
  truncated_ = false;
  done_ = terminated_;
}

int World::NumActive() const {
  return static_cast<int>(std::count_if(drones_.begin(), drones_.end(),
                                        [](const DroneState& d) { return d.Active(); }));
}

int World::team_cost() const {
  int c = 0;
  for (const auto& d : drones_) c += d.cost;
  return c;
}

int World::arrived() const {
  return static_cast<int>(std::count_if(drones_.begin(), drones_.end(), [](const DroneState& d) {
    return d.status == DroneStatus::kArrived;
  }));
}

bool World::Occupies(const DroneState& d, NodeId n) const {
  return OccupiesNode(d, n, config_.vanish_at_goal);
}

StepResult World::Step(const std::vector<NodeId>& actions) {
  if (done_) throw std::logic_error("World::Step called after the episode ended; call Reset");
  if (static_cast<int>(actions.size()) != NumDrones()) {
    throw std::invalid_argument("World::Step needs " + std::to_string(NumDrones()) +
                                " actions, got " + std::to_string(actions.size()));
  }
  if (drp_) return StepDrp(actions);
  const Graph& g = *graph_;
  const int n = NumDrones();
  StepResult result;
  result.rewards.assign(n, 0.0);
  ++step_;
  result.step = step_;

  // 1. Simultaneous moves. `flights` records the directed edge each drone occupies this step.
  struct Flight {
    EdgeId edge;
    NodeId from;
    DroneId drone;
  };
  std::vector<Flight> flights;
  std::vector<Event> invalid;
  int active_before = 0;
  for (DroneId i = 0; i < n; ++i) {
    DroneState& d = drones_[i];
    if (!d.Active()) continue;
    ++active_before;
    ++d.cost;
    result.rewards[i] -= 1.0;
    Position& p = d.pos;
    if (p.OnEdge()) {
      flights.push_back({g.FindEdge(p.node, p.next), p.node, i});
      if (++p.progress >= p.edge_steps) p = Position{p.next, kNoNode, 0, 0};
      continue;
    }
    const NodeId a = actions[i];
    if (a < 0 || a >= g.NumNodes()) {
      invalid.push_back(Event{EventType::kInvalidAction, i, kNoDrone, a, kNoNode});
      continue;
    }
    if (a == p.node) continue;
    const EdgeId e = g.FindEdge(p.node, a);
    if (e == kNoEdge) continue;  // not a neighbour: wait
    flights.push_back({e, p.node, i});
    const int k = g.edge(e).steps;
    if (k == 1) {
      p = Position{a, kNoNode, 0, 0};
    } else {
      p = Position{p.node, a, 1, k};
    }
  }

  // 2. Collisions. Head-on: two flights on one edge from opposite ends.
  std::vector<std::pair<DroneId, DroneId>> crashed_pairs;
  std::vector<Event> collisions;
  std::sort(flights.begin(), flights.end(), [](const Flight& a, const Flight& b) {
    return std::tie(a.edge, a.drone) < std::tie(b.edge, b.drone);
  });
  for (size_t s = 0; s < flights.size();) {
    size_t e = s;
    while (e < flights.size() && flights[e].edge == flights[s].edge) ++e;
    for (size_t a = s; a < e; ++a) {
      for (size_t b = a + 1; b < e; ++b) {
        if (flights[a].from != flights[b].from) {
          const Edge& edge = g.edge(flights[a].edge);
          const NodeId from = flights[a].from;
          const NodeId to = from == edge.u ? edge.v : edge.u;
          collisions.push_back(
              Event{EventType::kEdgeCollision, flights[a].drone, flights[b].drone, from, to});
        }
      }
    }
    s = e;
  }
  // Vertex: two drones AT one node at the end of the step (a parked drone counts when it stays).
  std::vector<std::pair<NodeId, DroneId>> at;
  for (DroneId i = 0; i < n; ++i) {
    const DroneState& d = drones_[i];
    if (!d.pos.OnEdge() && Occupies(d, d.pos.node)) at.emplace_back(d.pos.node, i);
  }
  std::sort(at.begin(), at.end());
  for (size_t s = 0; s < at.size();) {
    size_t e = s;
    while (e < at.size() && at[e].first == at[s].first) ++e;
    for (size_t a = s; a < e; ++a) {
      for (size_t b = a + 1; b < e; ++b) {
        collisions.push_back(
            Event{EventType::kVertexCollision, at[a].second, at[b].second, at[a].first, kNoNode});
      }
    }
    s = e;
  }
  for (const Event& c : collisions) {
    for (DroneId who : {c.drone, c.other}) {
      result.rewards[who] -= 1.0;
      if (drones_[who].status == DroneStatus::kActive) drones_[who].status = DroneStatus::kCrashed;
    }
  }
  result.collisions = static_cast<int>(collisions.size());
  total_collisions_ += result.collisions;

  // 3. Arrivals (a drone that crashed this step does not arrive).
  std::vector<Event> arrivals;
  for (DroneId i = 0; i < n; ++i) {
    DroneState& d = drones_[i];
    if (d.Active() && !d.pos.OnEdge() && d.pos.node == d.goal) {
      d.status = DroneStatus::kArrived;
      result.rewards[i] += 1.0;
      arrivals.push_back(Event{EventType::kArrived, i, kNoDrone, d.goal, kNoNode});
    }
  }

  result.team_reward = -active_before + static_cast<double>(arrivals.size()) - result.collisions;
  result.events = std::move(collisions);
  result.events.insert(result.events.end(), arrivals.begin(), arrivals.end());
  result.events.insert(result.events.end(), invalid.begin(), invalid.end());

  const bool collision_ends =
      result.collisions > 0 && config_.on_collision == CollisionMode::kEndEpisode;
  if (collision_ends || NumActive() == 0) {
    terminated_ = true;
  } else if (step_ >= config_.max_steps) {
    truncated_ = true;
  }
  result.terminated = terminated_;
  result.truncated = truncated_;
  done_ = terminated_ || truncated_;
  return result;
}

void World::MirrorDrp() {
  const auto& drp = drp_->drones();
  for (size_t i = 0; i < drp.size(); ++i) {
    const DrpDrone& d = drp[i];
    DroneState& s = drones_[i];
    s.pos = d.at != kNoNode ? Position{d.at, kNoNode, 0, 0} : Position{d.start, d.target, 0, 0};
    if (d.reached) s.status = DroneStatus::kArrived;
  }
}

StepResult World::StepDrp(const std::vector<NodeId>& actions) {
  const int n = NumDrones();
  // Not yet reached: a step of cost (the challenge's score is the arrival step).
  for (auto& d : drones_) {
    if (d.Active()) ++d.cost;
  }
  drp_->Step(actions.data());
  step_ = drp_->step();
  StepResult result;
  result.step = step_;
  result.rewards = drp_->rewards();
  for (double r : result.rewards) result.team_reward += r;
  for (DroneId i = 0; i < n; ++i) {
    if (drp_->drones()[i].arrival_step == step_) {
      result.events.push_back(Event{EventType::kArrived, i, kNoDrone, drones_[i].goal, kNoNode});
    }
  }
  result.collisions = drp_->collided() ? 1 : 0;
  total_collisions_ += result.collisions;
  MirrorDrp();
  done_ = drp_->done();
  if (done_) {
    terminated_ =
        drp_->goal() || (drp_->collided() && drp_->config().collision == DrpCollision::kTerminated);
    truncated_ = !terminated_;
    if (drp_->collided() && drp_->config().collision == DrpCollision::kTerminated) {
      for (auto& d : drones_) {
        if (d.Active()) d.status = DroneStatus::kCrashed;
      }
    }
  }
  result.terminated = terminated_;
  result.truncated = truncated_;
  return result;
}

}  // namespace skylane
