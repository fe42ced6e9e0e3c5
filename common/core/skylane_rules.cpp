#include "common/core/skylane_rules.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <tuple>

#include "common/core/rules.h"

namespace skylane {

namespace {

int NumActive(const std::vector<DroneState>& drones) {
  return static_cast<int>(
      std::count_if(drones.begin(), drones.end(), [](const DroneState& d) { return d.Active(); }));
}

// The directed edge a drone occupies this step.
struct Flight {
  EdgeId edge;
  NodeId from;
  DroneId drone;
};

}  // namespace

SkylaneRules::SkylaneRules(std::shared_ptr<const Graph> graph, const WorldConfig& config,
                           SkylaneRuleOptions options)
    : graph_(std::move(graph)), config_(config), options_(options) {
  if (!graph_) throw std::invalid_argument("SkylaneRules needs a graph");
  if (config_.rules != RuleSetKind::kSkylane) {
    throw std::invalid_argument(std::string("SkylaneRules built with rules = ") +
                                ToString(config_.rules));
  }
}

std::unique_ptr<RuleSet> SkylaneRules::Clone() const {
  return std::make_unique<SkylaneRules>(*this);
}

void SkylaneRules::Reset(const Task& task, EpisodeState* state) {
  const std::string problem = ValidateTask(task, graph_->NumNodes());
  if (!problem.empty()) throw std::invalid_argument("invalid task: " + problem);
  EpisodeState& s = *state;
  s.task = task;
  s.drones.assign(task.NumDrones(), DroneState{});
  for (int i = 0; i < task.NumDrones(); ++i) {
    s.drones[i].pos = Position{task.starts[i], kNoNode, 0, 0};
    s.drones[i].start = task.starts[i];
    s.drones[i].goal = task.goals[i];
  }
  s.step = 0;
  s.total_collisions = 0;
  s.terminated = task.NumDrones() == 0;
  s.truncated = false;
  s.done = s.terminated;
}

void SkylaneRules::ResetFrom(const std::vector<DroneState>& drones, int step, EpisodeState* state) {
  const int n = graph_->NumNodes();
  for (const DroneState& d : drones) {
    if (d.pos.node < 0 || d.pos.node >= n || d.pos.next >= n || d.start < 0 || d.start >= n ||
        d.goal < 0 || d.goal >= n) {
      throw std::invalid_argument("World::Reset(drones, step): a drone outside the map");
    }
  }
  EpisodeState& s = *state;
  s.task.starts.clear();
  s.task.goals.clear();
  for (const DroneState& d : drones) {
    s.task.starts.push_back(d.start);
    s.task.goals.push_back(d.goal);
  }
  s.drones = drones;
  s.step = step;
  s.total_collisions = 0;
  s.terminated = false;
  s.truncated = false;
  s.done = false;
}

void SkylaneRules::LegalActions(const EpisodeState& state, DroneId i,
                                std::vector<NodeId>* out) const {
  skylane::LegalActions(*graph_, state.drones[i], out);
}

bool SkylaneRules::Occupies(const DroneState& d, NodeId n) const {
  return OccupiesNode(d, n, config_.vanish_at_goal);
}

StepResult SkylaneRules::Step(const std::vector<NodeId>& actions, EpisodeState* state) {
  EpisodeState& st = *state;
  const Graph& g = *graph_;
  const int n = static_cast<int>(st.drones.size());
  StepResult result;
  result.rewards.assign(n, 0.0);
  ++st.step;
  result.step = st.step;

  // 1. Simultaneous moves. `flights` records the directed edge each drone occupies this step.
  std::vector<Flight> flights;
  std::vector<Event> invalid;
  int active_before = 0;
  for (DroneId i = 0; i < n; ++i) {
    DroneState& d = st.drones[i];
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
    const DroneState& d = st.drones[i];
    if (!d.pos.OnEdge() && OccupiesNode(d, d.pos.node, config_.vanish_at_goal))
      at.emplace_back(d.pos.node, i);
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
  if (!options_.collisions) collisions.clear();  // a free-flow ceiling: drones pass through
  for (const Event& c : collisions) {
    for (DroneId who : {c.drone, c.other}) {
      result.rewards[who] -= 1.0;
      if (st.drones[who].status == DroneStatus::kActive)
        st.drones[who].status = DroneStatus::kCrashed;
    }
  }
  result.collisions = static_cast<int>(collisions.size());
  st.total_collisions += result.collisions;

  // 3. Arrivals (a drone that crashed this step does not arrive).
  std::vector<Event> arrivals;
  for (DroneId i = 0; i < n; ++i) {
    DroneState& d = st.drones[i];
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
  if (collision_ends || (options_.end_when_none_active && NumActive(st.drones) == 0)) {
    st.terminated = true;
  } else if (st.step >= config_.max_steps) {
    st.truncated = true;
  }
  result.terminated = st.terminated;
  result.truncated = st.truncated;
  st.done = st.terminated || st.truncated;
  return result;
}

}  // namespace skylane
