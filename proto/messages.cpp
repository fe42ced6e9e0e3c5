#include "proto/messages.h"

#include <limits>
#include <stdexcept>

#include "common/core/rules.h"
#include "common/drp/drp_episode.h"
#include "common/drp/drp_rules.h"
#include "common/lifelong/lifelong_rules.h"
#include "proto/frame_codec.h"
#include "proto/wire.h"

namespace skylane::wire {

RoomConfig ToWire(const RoomSpec& spec) {
  RoomConfig c;
  c.set_name(spec.name);
  c.set_map(spec.map);
  c.set_num_drones(spec.num_drones);
  c.set_seed(spec.seed);
  c.set_vanish_at_goal(spec.vanish_at_goal && !spec.lifelong);  // lifelong drones stay
  c.set_on_collision(spec.on_collision == skylane::CollisionMode::kEndEpisode
                         ? COLLISION_END_EPISODE
                         : COLLISION_REMOVE_DRONES);
  c.set_max_steps(spec.max_steps);
  c.set_step_timeout_ms(spec.step_timeout_ms);
  c.set_max_episodes(spec.max_episodes);
  if (spec.rules == skylane::RuleSetKind::kDrp) {
    c.set_rules(RULES_DRP);
    c.set_drp_collision(spec.drp_collision == skylane::DrpCollision::kBounceback ? DRP_BOUNCEBACK
                                                                                 : DRP_TERMINATED);
  }
  for (NodeId v : spec.starts) c.add_starts(v);
  for (NodeId v : spec.goals) c.add_goals(v);
  if (spec.lifelong) {
    c.set_mode(MODE_LIFELONG);
    c.set_order_rate(spec.order_rate);
    for (NodeId v : spec.depots) c.add_depots(v);
    c.set_order_deadline(spec.order_deadline);
  }
  return c;
}

RoomSpec FromWire(const RoomConfig& c) {
  RoomSpec spec;
  spec.name = c.name();
  spec.map = c.map().empty() ? spec.map : c.map();
  spec.num_drones = c.num_drones();
  spec.seed = c.seed();
  spec.vanish_at_goal = c.vanish_at_goal();
  spec.on_collision = c.on_collision() == COLLISION_REMOVE_DRONES
                          ? skylane::CollisionMode::kRemoveDrones
                          : skylane::CollisionMode::kEndEpisode;
  spec.max_steps = c.max_steps();
  spec.step_timeout_ms = c.step_timeout_ms();
  spec.max_episodes = c.max_episodes();
  spec.rules = c.rules() == RULES_DRP ? skylane::RuleSetKind::kDrp : skylane::RuleSetKind::kSkylane;
  spec.drp_collision = c.drp_collision() == DRP_BOUNCEBACK ? skylane::DrpCollision::kBounceback
                                                           : skylane::DrpCollision::kTerminated;
  spec.starts.assign(c.starts().begin(), c.starts().end());
  spec.goals.assign(c.goals().begin(), c.goals().end());
  spec.lifelong = c.mode() == MODE_LIFELONG;
  if (spec.lifelong) {
    if (c.order_rate() != 0.0) spec.order_rate = c.order_rate();  // 0 = the default
    spec.depots.assign(c.depots().begin(), c.depots().end());
    spec.order_deadline = c.order_deadline();
  }
  return spec;
}

namespace {

// DRP rooms: each drone's point and DRP state on its view, every drone's onehot_fov observation.
template <typename Message>
void AddDrp(const World& world, Message* m) {
  const DrpEpisode* drp = DrpEpisodeOf(world);
  if (drp == nullptr) return;
  std::vector<double> obs;
  for (DroneId i = 0; i < drp->NumDrones(); ++i) {
    const DrpDrone& d = drp->drones()[i];
    DroneView* v = m->mutable_drones(i);
    v->set_x(d.x);
    v->set_y(d.y);
    v->set_drp_wait(d.wait);
    v->set_drp_distance(d.distance);
    v->set_drp_done(d.done);
    v->set_drp_start(d.start);
    v->set_drp_target(d.target == d.start ? -1 : d.target);
    NodeId hot_node[2];
    double hot_value[2];
    const int k = drp->PositionEntries(i, hot_node, hot_value);
    for (int s = 0; s < k; ++s) {
      v->add_drp_hot_nodes(hot_node[s]);
      v->add_drp_hot_values(hot_value[s]);
    }
    v->set_drp_current_goal(d.current_goal == kNoNode ? -1 : d.current_goal);
    drp->Observation(i, &obs);
    for (double x : obs) m->add_drp_obs(x);
  }
}

// Lifelong rooms: each drone's current order on its view.
template <typename Message>
void AddOrders(const World& world, Message* m) {
  const LifelongRules* l = LifelongOf(world);
  if (l == nullptr) return;
  for (DroneId i = 0; i < world.NumDrones(); ++i) m->mutable_drones(i)->set_order(l->order_of(i));
}

OrderEventKind ToWire(skylane::OrderEvent::Kind k) {
  using Kind = skylane::OrderEvent::Kind;
  switch (k) {
    case Kind::kAssigned:
      return ORDER_ASSIGNED;
    case Kind::kPickedUp:
      return ORDER_PICKED_UP;
    case Kind::kDelivered:
      return ORDER_DELIVERED;
    case Kind::kDropped:
      return ORDER_DROPPED;
  }
  return ORDER_ASSIGNED;
}

}  // namespace

void AddWorldExtras(const World& world, SwarmObservation* m) {
  AddDrp(world, m);
  AddOrders(world, m);
}

RoomInfo RoomInfoMessage(const RoomSpec& spec, const std::vector<bool>& claimed, uint64_t episode,
                         bool running, bool closed) {
  RoomInfo info;
  *info.mutable_config() = ToWire(spec);
  for (bool c : claimed) info.add_claimed(c);
  info.set_episode(episode);
  info.set_running(running);
  info.set_closed(closed);
  return info;
}

Envelope EpisodeStartMessage(const RoomSpec& spec, uint64_t episode, const Task& task) {
  Envelope env;
  auto* s = env.mutable_episode_start();
  s->set_room(spec.name);
  s->set_episode(episode);
  s->set_seed(spec.seed);
  for (NodeId v : task.starts) s->add_starts(v);
  for (NodeId v : task.goals) s->add_goals(v);
  s->set_max_steps(spec.max_steps);
  return env;
}

Envelope ObservationMessage(const std::string& room, uint64_t episode, const World& world,
                            DroneId drone, const std::vector<bool>& controlled) {
  Envelope env;
  auto* o = env.mutable_observation();
  o->set_room(room);
  o->set_episode(episode);
  o->set_step(world.step());
  o->set_drone(drone);
  const auto& drones = world.drones();
  for (DroneId i = 0; i < world.NumDrones(); ++i) {
    auto* v = o->add_drones();
    *v = ToWire(drones[i], i);
    if (i < static_cast<DroneId>(controlled.size()) && !controlled[i]) v->set_uncontrolled(true);
  }
  if (DrpEpisodeOf(world) != nullptr) {
    std::vector<NodeId> legal;
    LegalActions(world, drone, &legal);
    std::vector<bool> mask(world.graph().NumNodes(), false);
    for (NodeId v : legal) mask[v] = true;
    for (bool b : mask) o->add_action_mask(b);
    AddDrp(world, o);
  } else {
    for (bool b : LegalActionMask(world.graph(), drones[drone])) o->add_action_mask(b);
  }
  AddOrders(world, o);
  return env;
}

Event ServerEvent(EventType type, DroneId drone, NodeId node) {
  Event e;
  e.set_type(type);
  e.set_drone(drone);
  e.set_other(-1);
  e.set_node(node);
  e.set_node2(-1);
  return e;
}

Envelope StepResultMessage(const std::string& room, uint64_t episode, const skylane::StepResult& r,
                           const std::vector<Event>& server_events,
                           const std::vector<NodeId>& applied, const World& world, bool swarm) {
  Envelope env;
  auto* m = env.mutable_step_result();
  m->set_room(room);
  m->set_episode(episode);
  m->set_step(r.step);
  m->set_team_reward(r.team_reward);
  for (double x : r.rewards) m->add_rewards(x);
  for (const auto& e : r.events) *m->add_events() = ToWire(e);
  for (const auto& e : server_events) *m->add_events() = e;
  m->set_collisions(r.collisions);
  m->set_terminated(r.terminated);
  m->set_truncated(r.truncated);
  for (NodeId a : applied) m->add_actions(a);
  if (swarm) {
    m->set_swarm(true);  // the drones follow in the SwarmObservation
    if (const DrpEpisode* drp = DrpEpisodeOf(world)) {
      m->set_drp_collision(drp->collided());
      m->set_drp_timeup(drp->timeup());
    }
  } else {
    const auto& after = world.drones();
    for (DroneId i = 0; i < world.NumDrones(); ++i) *m->add_drones() = ToWire(after[i], i);
    if (const DrpEpisode* drp = DrpEpisodeOf(world)) {
      AddDrp(world, m);
      m->set_drp_collision(drp->collided());
      m->set_drp_timeup(drp->timeup());
    }
    AddOrders(world, m);
  }
  if (const LifelongRules* l = LifelongOf(world)) {
    for (const skylane::OrderEvent& e : l->events()) {
      const Order& o = l->orders()[e.order];
      wire::OrderEvent* w = m->add_order_events();
      w->set_kind(ToWire(e.kind));
      w->set_order(e.order);
      w->set_drone(e.drone);
      w->set_node(e.node);
      w->set_arrival(o.arrival);
      w->set_pickup(o.pickup);
      w->set_dropoff(o.dropoff);
      w->set_deadline(o.deadline);
    }
  }
  return env;
}

Envelope EpisodeEndMessage(const std::string& room, uint64_t episode, const World& world,
                           bool aborted, uint64_t transcript_hash) {
  Envelope env;
  auto* e = env.mutable_episode_end();
  e->set_room(room);
  e->set_episode(episode);
  e->set_steps(world.step());
  e->set_num_drones(world.NumDrones());
  e->set_arrived(world.arrived());
  e->set_team_cost(world.team_cost());
  e->set_collisions(world.total_collisions());
  e->set_terminated(world.terminated());
  e->set_truncated(world.truncated());
  e->set_aborted(aborted);
  e->set_transcript_hash(transcript_hash);
  return env;
}

Frame MakeFrame(const Envelope& message) {
  // One buffer: the length prefix, then the message serialized in place (no payload copy).
  const std::size_t size = message.ByteSizeLong();
  if (size > std::numeric_limits<uint32_t>::max()) {
    throw std::length_error("messages.cpp MakeFrame: a message of " + std::to_string(size) +
                            " bytes does not fit a 32-bit length prefix");
  }
  auto frame = std::make_shared<std::string>(kFrameHeaderSize + size, '\0');
  const auto n = static_cast<uint32_t>(size);
  char* out = frame->data();
  out[0] = static_cast<char>((n >> 24) & 0xFF);
  out[1] = static_cast<char>((n >> 16) & 0xFF);
  out[2] = static_cast<char>((n >> 8) & 0xFF);
  out[3] = static_cast<char>(n & 0xFF);
  if (!message.SerializeToArray(out + kFrameHeaderSize, static_cast<int>(size))) {
    throw std::runtime_error("failed to serialize an outgoing message");
  }
  return frame;
}

}  // namespace skylane::wire
