#include "proto/wire.h"

#include <stdexcept>
#include <string>

namespace skylane::wire {

DroneView ToWire(const DroneState& s, DroneId id) {
  DroneView v;
  ToWire(s, id, &v);
  return v;
}

void ToWire(const DroneState& s, DroneId id, DroneView* out) {
  DroneView& v = *out;
  v.Clear();
  v.set_drone(id);
  v.set_kind(s.pos.OnEdge() ? ON_EDGE : AT_NODE);
  v.set_node(s.pos.node);
  v.set_next(s.pos.next);
  v.set_progress(s.pos.progress);
  v.set_edge_steps(s.pos.edge_steps);
  switch (s.status) {
    case skylane::DroneStatus::kActive:
      v.set_status(STATUS_ACTIVE);
      break;
    case skylane::DroneStatus::kArrived:
      v.set_status(STATUS_ARRIVED);
      break;
    case skylane::DroneStatus::kCrashed:
      v.set_status(STATUS_CRASHED);
      break;
  }
  v.set_start(s.start);
  v.set_goal(s.goal);
  v.set_cost(s.cost);
}

DroneState FromWire(const DroneView& v) {
  DroneState s;
  s.pos.node = v.node();
  s.pos.next = v.kind() == ON_EDGE ? v.next() : kNoNode;
  s.pos.progress = v.kind() == ON_EDGE ? v.progress() : 0;
  s.pos.edge_steps = v.kind() == ON_EDGE ? v.edge_steps() : 0;
  switch (v.status()) {
    case STATUS_ARRIVED:
      s.status = skylane::DroneStatus::kArrived;
      break;
    case STATUS_CRASHED:
      s.status = skylane::DroneStatus::kCrashed;
      break;
    default:
      s.status = skylane::DroneStatus::kActive;
      break;
  }
  s.start = v.start();
  s.goal = v.goal();
  s.cost = v.cost();
  return s;
}

std::vector<DroneState> FromWire(const google::protobuf::RepeatedPtrField<DroneView>& views) {
  std::vector<DroneState> out;
  out.reserve(views.size());
  for (const auto& v : views) out.push_back(FromWire(v));
  return out;
}

Event ToWire(const skylane::Event& e) {
  Event w;
  switch (e.type) {
    case skylane::EventType::kArrived:
      w.set_type(EVENT_ARRIVED);
      break;
    case skylane::EventType::kVertexCollision:
      w.set_type(EVENT_VERTEX_COLLISION);
      break;
    case skylane::EventType::kEdgeCollision:
      w.set_type(EVENT_EDGE_COLLISION);
      break;
    case skylane::EventType::kInvalidAction:
      w.set_type(EVENT_INVALID_ACTION);
      break;
  }
  w.set_drone(e.drone);
  w.set_other(e.other);
  w.set_node(e.node);
  w.set_node2(e.node2);
  return w;
}

bool IsWorldEvent(wire::EventType type) {
  return type == EVENT_ARRIVED || type == EVENT_VERTEX_COLLISION || type == EVENT_EDGE_COLLISION ||
         type == EVENT_INVALID_ACTION;
}

skylane::Event FromWire(const Event& w) {
  skylane::Event e;
  switch (w.type()) {
    case EVENT_VERTEX_COLLISION:
      e.type = skylane::EventType::kVertexCollision;
      break;
    case EVENT_EDGE_COLLISION:
      e.type = skylane::EventType::kEdgeCollision;
      break;
    case EVENT_INVALID_ACTION:
      e.type = skylane::EventType::kInvalidAction;
      break;
    default:
      e.type = skylane::EventType::kArrived;
      break;
  }
  e.drone = w.drone();
  e.other = w.other();
  e.node = w.node();
  e.node2 = w.node2();
  return e;
}

MapInfo ToWire(const Graph& graph, const std::string& name) {
  MapInfo m;
  m.set_name(name);
  m.set_step_length(graph.step_length());
  for (NodeId n = 0; n < graph.NumNodes(); ++n) {
    auto* node = m.add_nodes();
    node->set_id(n);
    node->set_name(graph.node(n).name);
    node->set_x(graph.node(n).x);
    node->set_y(graph.node(n).y);
  }
  for (const auto& e : graph.edges()) {
    auto* edge = m.add_edges();
    edge->set_u(e.u);
    edge->set_v(e.v);
    edge->set_cost(e.cost);
    edge->set_steps(e.steps);
  }
  return m;
}

std::shared_ptr<const Graph> GraphFromWire(const MapInfo& m) {
  auto g = std::make_shared<Graph>(m.step_length() > 0 ? m.step_length() : kDefaultStepLength);
  for (int i = 0; i < m.nodes_size(); ++i) {
    const auto& n = m.nodes(i);
    if (n.id() != i) {
      throw std::invalid_argument("map '" + m.name() + "': node " + std::to_string(i) + " has id " +
                                  std::to_string(n.id()) + " (ids must be dense)");
    }
    g->AddNode(Node{n.name(), n.x(), n.y()});
  }
  for (const auto& e : m.edges()) {
    const EdgeId id = g->AddEdge(e.u(), e.v(), e.cost());
    if (g->edge(id).steps != e.steps()) {
      throw std::invalid_argument("map '" + m.name() + "': edge " + std::to_string(e.u()) + "-" +
                                  std::to_string(e.v()) + " says " + std::to_string(e.steps()) +
                                  " steps, cost gives " + std::to_string(g->edge(id).steps));
    }
  }
  return g;
}

skylane::StepResult FromWire(const StepResult& w) {
  skylane::StepResult r;
  r.step = w.step();
  r.team_reward = w.team_reward();
  r.rewards.assign(w.rewards().begin(), w.rewards().end());
  for (const auto& e : w.events()) {
    if (IsWorldEvent(e.type())) r.events.push_back(FromWire(e));
  }
  r.collisions = w.collisions();
  r.terminated = w.terminated();
  r.truncated = w.truncated();
  return r;
}

void TranscriptHash::Mix(int64_t v) {
  auto u = static_cast<uint64_t>(v);
  for (int i = 0; i < 8; ++i) {
    hash_ ^= (u >> (8 * i)) & 0xFF;
    hash_ *= 1099511628211ull;
  }
}

void TranscriptHash::Add(const skylane::StepResult& r) {
  Mix(r.step);
  Mix(static_cast<int64_t>(r.events.size()));
  for (const auto& e : r.events) {
    Mix(static_cast<int64_t>(e.type));
    Mix(e.drone);
    Mix(e.other);
    Mix(e.node);
    Mix(e.node2);
  }
  Mix(r.collisions);
  Mix(r.terminated ? 1 : 0);
  Mix(r.truncated ? 1 : 0);
}

}  // namespace skylane::wire
