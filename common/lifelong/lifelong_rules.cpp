#include "common/lifelong/lifelong_rules.h"

#include <algorithm>
#include <stdexcept>

#include "common/core/rules.h"

namespace skylane {

namespace {

SkylaneRuleOptions LifelongOptions(const LifelongConfig& c) {
  SkylaneRuleOptions o;
  o.end_when_none_active = false;
  o.collisions = c.collisions;
  return o;
}

std::shared_ptr<const Graph> GraphOf(const std::shared_ptr<const ShortestPaths>& paths) {
  if (!paths) throw std::invalid_argument("LifelongRules needs shortest paths");
  return paths->graph_ptr();
}

}  // namespace

const char* ToString(OrderPhase p) {
  switch (p) {
    case OrderPhase::kIdle:
      return "idle";
    case OrderPhase::kToPickup:
      return "to_pickup";
    case OrderPhase::kToDropoff:
      return "to_dropoff";
  }
  return "?";
}

const char* ToString(OrderEvent::Kind k) {
  switch (k) {
    case OrderEvent::Kind::kAssigned:
      return "assigned";
    case OrderEvent::Kind::kPickedUp:
      return "picked_up";
    case OrderEvent::Kind::kDelivered:
      return "delivered";
    case OrderEvent::Kind::kDropped:
      return "dropped";
  }
  return "?";
}

LifelongRules::LifelongRules(std::shared_ptr<const ShortestPaths> paths, const WorldConfig& config,
                             LifelongConfig lifelong)
    : paths_(paths),
      config_(config),
      lifelong_(std::move(lifelong)),
      inner_(GraphOf(paths), config, LifelongOptions(lifelong_)),
      assigner_(MakeAssigner(lifelong_.assigner, paths)) {
  if (config_.vanish_at_goal) {
    throw std::invalid_argument(
        "lifelong mode keeps drones in the world: vanish_at_goal must be false");
  }
  const int n = paths_->graph().NumNodes();
  for (size_t k = 0; k < lifelong_.orders.size(); ++k) {
    const Order& o = lifelong_.orders[k];
    if (o.pickup < 0 || o.pickup >= n || o.dropoff < 0 || o.dropoff >= n || o.arrival < 0 ||
        (k > 0 && o.arrival < lifelong_.orders[k - 1].arrival)) {
      throw std::invalid_argument("lifelong order " + std::to_string(k) +
                                  ": outside the map or out of arrival order");
    }
  }
  if (lifelong_.orders.empty()) GenerateOrders(n, lifelong_.stream, 0);  // checks the stream
}

LifelongRules::LifelongRules(const LifelongRules& other)
    : paths_(other.paths_),
      config_(other.config_),
      lifelong_(other.lifelong_),
      inner_(other.inner_),
      assigner_(other.assigner_->Clone()),
      orders_(other.orders_),
      next_release_(other.next_release_),
      waiting_(other.waiting_),
      phase_(other.phase_),
      order_of_(other.order_of_),
      still_(other.still_),
      picked_at_(other.picked_at_),
      delivered_(other.delivered_),
      events_(other.events_),
      stats_(other.stats_) {}

std::unique_ptr<RuleSet> LifelongRules::Clone() const {
  return std::make_unique<LifelongRules>(*this);
}

void LifelongRules::Reset(const Task& task, EpisodeState* state) {
  const int n = paths_->graph().NumNodes();
  std::vector<char> used(n, 0);
  for (size_t i = 0; i < task.starts.size(); ++i) {
    const NodeId v = task.starts[i];
    if (v < 0 || v >= n) {
      throw std::invalid_argument("invalid task: drone " + std::to_string(i) + ": start " +
                                  std::to_string(v) + " is not a node");
    }
    if (used[v]++) {
      throw std::invalid_argument("invalid task: drone " + std::to_string(i) + ": start " +
                                  std::to_string(v) + " is shared with another drone");
    }
  }
  orders_ = lifelong_.orders.empty() ? GenerateOrders(n, lifelong_.stream, config_.max_steps)
                                     : lifelong_.orders;
  for (size_t k = 0; k < orders_.size(); ++k) orders_[k].id = static_cast<int>(k);
  next_release_ = 0;
  waiting_.clear();
  const int drones = task.NumDrones();
  phase_.assign(drones, OrderPhase::kIdle);
  order_of_.assign(drones, -1);
  still_.assign(drones, 0);
  picked_at_.assign(orders_.size(), -1);
  delivered_.assign(orders_.size(), 0);
  events_.clear();
  stats_ = LifelongStats{};
  EpisodeState& s = *state;
  s.task = Task{task.starts, task.starts};
  s.drones.assign(drones, DroneState{});
  for (int i = 0; i < drones; ++i) {
    DroneState& d = s.drones[i];
    d.pos = Position{task.starts[i], kNoNode, 0, 0};
    d.start = d.goal = task.starts[i];
    d.status = DroneStatus::kArrived;  // idle: holds its node
  }
  s.step = 0;
  s.total_collisions = 0;
  s.terminated = false;
  s.truncated = false;
  s.done = false;
  ReleaseAndAssign(state);
}

void LifelongRules::ReleaseAndAssign(EpisodeState* state) {
  EpisodeState& s = *state;
  while (next_release_ < orders_.size() && orders_[next_release_].arrival <= s.step) {
    waiting_.push_back(static_cast<int>(next_release_++));
    ++stats_.released;
  }
  if (waiting_.empty()) return;
  std::vector<IdleDrone> idle;
  for (DroneId i = 0; i < static_cast<DroneId>(s.drones.size()); ++i) {
    const DroneState& d = s.drones[i];
    if (phase_[i] == OrderPhase::kIdle && d.status == DroneStatus::kArrived && !d.pos.OnEdge()) {
      idle.push_back(IdleDrone{i, d.pos.node});
    }
  }
  if (idle.empty()) return;
  std::vector<std::pair<int, DroneId>> pairs;
  assigner_->Assign(waiting_, orders_, idle, &pairs);
  if (pairs.empty()) return;
  std::vector<char> given(orders_.size(), 0);
  for (const auto& [id, i] : pairs) {
    given[id] = 1;
    const Order& o = orders_[id];
    DroneState& d = s.drones[i];
    ++stats_.assigned;
    order_of_[i] = id;
    events_.push_back(OrderEvent{OrderEvent::Kind::kAssigned, id, i, d.pos.node});
    d.status = DroneStatus::kActive;
    if (d.pos.node == o.pickup) {  // already there: picked up at once
      PickUp(i, s.step, &d);
    } else {
      phase_[i] = OrderPhase::kToPickup;
      d.goal = o.pickup;
    }
    still_[i] = 0;
  }
  std::deque<int> left;
  for (int id : waiting_) {
    if (!given[id]) left.push_back(id);
  }
  waiting_.swap(left);
}

void LifelongRules::PickUp(DroneId i, int step, DroneState* d) {
  const int id = order_of_[i];
  const Order& o = orders_[id];
  picked_at_[id] = step;
  ++stats_.picked_up;
  stats_.wait_steps.push_back(step - o.arrival);
  events_.push_back(OrderEvent{OrderEvent::Kind::kPickedUp, id, i, d->pos.node});
  phase_[i] = OrderPhase::kToDropoff;
  d->goal = o.dropoff;
  d->status = DroneStatus::kActive;  // on to the drop-off
}

StepResult LifelongRules::Step(const std::vector<NodeId>& actions, EpisodeState* state) {
  // A step counts as idle for a drone that had no order during it (before this step's news).
  std::vector<Position> before(state->drones.size());
  std::vector<char> had_order(state->drones.size());
  for (size_t i = 0; i < before.size(); ++i) {
    before[i] = state->drones[i].pos;
    had_order[i] = phase_[i] != OrderPhase::kIdle;
  }
  if (lifelong_.idle_moves) {
    // An idle drone that names a neighbour makes way: it flies there as an active drone whose
    // goal is that neighbour, and is idle (arrived) again when it gets there.
    const Graph& g = paths_->graph();
    for (size_t i = 0; i < before.size(); ++i) {
      DroneState& d = state->drones[i];
      if (phase_[i] != OrderPhase::kIdle || d.status != DroneStatus::kArrived || d.pos.OnEdge()) {
        continue;
      }
      const NodeId a = actions[i];
      if (a == d.pos.node || !g.ValidNode(a) || g.FindEdge(d.pos.node, a) == kNoEdge) continue;
      d.status = DroneStatus::kActive;
      d.goal = a;
    }
  }
  StepResult r = inner_.Step(actions, state);
  EpisodeState& s = *state;
  events_.clear();
  stats_.collisions += r.collisions;
  for (const Event& e : r.events) {
    if (e.type != EventType::kArrived) continue;
    const DroneId i = e.drone;
    const int id = order_of_[i];
    if (id < 0) continue;
    const Order& o = orders_[id];
    DroneState& d = s.drones[i];
    if (phase_[i] == OrderPhase::kToPickup) {
      PickUp(i, s.step, &d);
    } else if (phase_[i] == OrderPhase::kToDropoff) {
      delivered_[id] = 1;
      ++stats_.delivered;
      if (o.deadline >= 0 && s.step > o.deadline) ++stats_.late;
      stats_.service_steps.push_back(s.step - o.arrival);
      events_.push_back(OrderEvent{OrderEvent::Kind::kDelivered, id, i, d.pos.node});
      phase_[i] = OrderPhase::kIdle;
      order_of_[i] = -1;  // stays kArrived: idle, holding its node
    }
  }
  for (DroneId i = 0; i < static_cast<DroneId>(s.drones.size()); ++i) {
    DroneState& d = s.drones[i];
    if (d.status == DroneStatus::kCrashed && order_of_[i] >= 0) {
      const int id = order_of_[i];
      if (phase_[i] == OrderPhase::kToPickup) {
        waiting_.push_front(id);  // given back: the next idle drone takes it
      } else {
        ++stats_.dropped;
      }
      events_.push_back(OrderEvent{OrderEvent::Kind::kDropped, id, i, d.pos.node});
      order_of_[i] = -1;
      phase_[i] = OrderPhase::kIdle;
    }
    ++stats_.drone_steps;
    if (!had_order[i]) {
      ++stats_.idle_drone_steps;
      still_[i] = 0;
    } else if (d.pos == before[i]) {
      stats_.longest_stuck = std::max(stats_.longest_stuck, ++still_[i]);
    } else {
      still_[i] = 0;
    }
  }
  if (!s.done) ReleaseAndAssign(state);
  return r;
}

void LifelongRules::LegalActions(const EpisodeState& state, DroneId i,
                                 std::vector<NodeId>* out) const {
  const DroneState& d = state.drones[i];
  if (lifelong_.idle_moves && phase_[i] == OrderPhase::kIdle && d.status == DroneStatus::kArrived &&
      !d.pos.OnEdge()) {
    out->clear();  // an idle drone may wait or make way to any neighbour
    out->push_back(d.pos.node);
    for (const Neighbor& nb : paths_->graph().Neighbors(d.pos.node)) out->push_back(nb.node);
    return;
  }
  inner_.LegalActions(state, i, out);
}

bool LifelongRules::Occupies(const DroneState& d, NodeId n) const { return inner_.Occupies(d, n); }

int64_t LifelongRules::DeadlineMisses(int step) const {
  int64_t open_late = 0;
  for (size_t k = 0; k < next_release_; ++k) {
    if (!delivered_[k] && orders_[k].deadline >= 0 && step > orders_[k].deadline) ++open_late;
  }
  return stats_.late + open_late;
}

const LifelongRules* LifelongOf(const World& world) {
  return dynamic_cast<const LifelongRules*>(&world.rule_set());
}

World MakeLifelongWorld(std::shared_ptr<const ShortestPaths> paths, WorldConfig config,
                        LifelongConfig lifelong) {
  if (!paths) throw std::invalid_argument("a lifelong world needs shortest paths");
  config.vanish_at_goal = false;
  CheckWorldConfig(config);
  auto rules = std::make_unique<LifelongRules>(paths, config, std::move(lifelong));
  return World(paths->graph_ptr(), config, std::move(rules));
}

}  // namespace skylane
