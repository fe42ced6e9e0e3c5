#include "server/room.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "common/core/rules.h"
#include "common/core/task.h"

namespace skylane::server {

namespace asio = boost::asio;

Room::Room(asio::io_context& io, RoomSpec spec, Map map)
    : io_(io),
      spec_(std::move(spec)),
      map_(std::move(map)),
      map_message_(wire::ToWire(*map_.graph, map_.name)),
      world_(map_.graph, WorldConfig{spec_.vanish_at_goal, spec_.on_collision, spec_.max_steps}),
      step_timer_(io),
      alive_(std::make_shared<bool>(true)),
      owner_(spec_.num_drones, nullptr) {}

Room::~Room() { *alive_ = false; }

wire::RoomInfo Room::Info() const {
  wire::RoomInfo info;
  auto* c = info.mutable_config();
  c->set_name(spec_.name);
  c->set_map(spec_.map);
  c->set_num_drones(spec_.num_drones);
  c->set_seed(spec_.seed);
  c->set_vanish_at_goal(spec_.vanish_at_goal);
  c->set_on_collision(spec_.on_collision == CollisionMode::kEndEpisode
                          ? wire::COLLISION_END_EPISODE
                          : wire::COLLISION_REMOVE_DRONES);
  c->set_max_steps(spec_.max_steps);
  c->set_step_timeout_ms(spec_.step_timeout_ms);
  c->set_max_episodes(spec_.max_episodes);
  for (Session* o : owner_) info.add_claimed(o != nullptr);
  info.set_episode(episode_);
  info.set_running(running_);
  info.set_closed(closed_);
  return info;
}

std::vector<DroneId> Room::DronesOf(const Session& session) const {
  std::vector<DroneId> out;
  for (DroneId d = 0; d < static_cast<DroneId>(owner_.size()); ++d) {
    if (owner_[d] == &session) out.push_back(d);
  }
  return out;
}

int Room::NumClaimed() const {
  return static_cast<int>(
      std::count_if(owner_.begin(), owner_.end(), [](Session* s) { return s != nullptr; }));
}

void Room::Broadcast(const wire::Envelope& message) {
  const auto members = members_;  // a member may leave while we send
  for (auto& m : members) m->Send(message);
}

void Room::Join(const std::shared_ptr<Session>& session) {
  if (std::find(members_.begin(), members_.end(), session) == members_.end()) {
    members_.push_back(session);
  }
  session->SetRoom(this);
  spdlog::info("room {}: {} joined ({} members)", spec_.name, session->label(), members_.size());
}

void Room::Leave(Session& session, const std::string& reason) {
  const auto drones = DronesOf(session);
  for (DroneId d : drones) {
    owner_[d] = nullptr;
    if (d < static_cast<DroneId>(required_.size())) required_[d] = false;
  }
  members_.erase(std::remove_if(members_.begin(), members_.end(),
                                [&](const auto& m) { return m.get() == &session; }),
                 members_.end());
  session.SetRoom(nullptr);
  spdlog::info("room {}: {} left ({}), released {} drone(s); {} members", spec_.name,
               session.label(), reason, drones.size(), members_.size());
  if (!running_) return;
  if (NumClaimed() == 0) {
    spdlog::warn("room {}: no controller left; episode {} aborted", spec_.name, episode_);
    EndEpisode(/*aborted=*/true);
    return;
  }
  CheckAllActed();
}

void Room::SendClaimed(Session& session) {
  wire::Envelope env;
  for (DroneId d : DronesOf(session)) env.mutable_claimed()->add_drones(d);
  session.Send(env);
}

void Room::Claim(Session& session, const wire::ClaimDrones& claim) {
  if (closed_) {
    session.SendError(wire::UNKNOWN_ROOM, "room '" + spec_.name + "' is closed");
    return;
  }
  std::vector<DroneId> wanted;
  if (claim.drones_size() > 0) {
    for (int32_t d : claim.drones()) {
      if (d < 0 || d >= spec_.num_drones) {
        session.SendError(wire::DRONE_OUT_OF_RANGE,
                          "drone " + std::to_string(d) + " is out of range: room '" + spec_.name +
                              "' has drones 0.." + std::to_string(spec_.num_drones - 1));
        return;
      }
      if (owner_[d] != nullptr && owner_[d] != &session) {
        session.SendError(wire::DRONE_TAKEN, "drone " + std::to_string(d) + " of room '" +
                                                 spec_.name + "' is controlled by " +
                                                 owner_[d]->label());
        return;
      }
      wanted.push_back(d);
    }
  } else {
    if (claim.count() < 1) {
      session.SendError(wire::DRONE_OUT_OF_RANGE,
                        "ClaimDrones needs drone indices or a count >= 1, got count " +
                            std::to_string(claim.count()));
      return;
    }
    for (DroneId d = 0; d < spec_.num_drones && static_cast<int>(wanted.size()) < claim.count();
         ++d) {
      if (owner_[d] == nullptr) wanted.push_back(d);
    }
    if (static_cast<int>(wanted.size()) < claim.count()) {
      session.SendError(wire::DRONE_TAKEN, "room '" + spec_.name + "' has only " +
                                               std::to_string(wanted.size()) + " free drone(s), " +
                                               std::to_string(claim.count()) + " requested");
      return;
    }
  }
  for (DroneId d : wanted) owner_[d] = &session;
  spdlog::info("room {}: {} claimed drone(s) {}; {}/{} claimed", spec_.name, session.label(),
               fmt::join(wanted, ","), NumClaimed(), spec_.num_drones);
  SendClaimed(session);
  if (running_) {
    // Join the current step at once if the drone still has to act.
    for (DroneId d : wanted) {
      if (d < world_.NumDrones() && world_.drones()[d].Active() && !acted_[d]) {
        required_[d] = true;
        SendObservation(d);
      }
    }
  } else {
    MaybeStartEpisode();
  }
}

void Room::Release(Session& session, const wire::ReleaseDrones& release) {
  for (int32_t d : release.drones()) {
    if (d < 0 || d >= spec_.num_drones || owner_[d] != &session) {
      session.SendError(wire::NOT_YOUR_DRONE,
                        "cannot release drone " + std::to_string(d) + ": not yours");
      return;
    }
  }
  for (int32_t d : release.drones()) {
    owner_[d] = nullptr;
    if (d < static_cast<int32_t>(required_.size())) required_[d] = false;
  }
  SendClaimed(session);
  if (running_) {
    if (NumClaimed() == 0) {
      EndEpisode(true);
    } else {
      CheckAllActed();
    }
  }
}

void Room::MaybeStartEpisode() {
  if (closed_ || running_) return;
  const int claimed = NumClaimed();
  // The first episode waits for every drone to be claimed; afterwards any controller keeps the
  // room going (unclaimed drones wait in place).
  if (claimed == spec_.num_drones || (started_once_ && claimed > 0)) StartEpisode();
}

void Room::StartEpisode() {
  const Task task = GenerateTask(map_.graph->NumNodes(), spec_.num_drones, spec_.seed, episode_);
  world_.Reset(task);
  running_ = true;
  started_once_ = true;
  transcript_ = wire::TranscriptHash{};
  episode_collisions_ = 0;
  const int n = world_.NumDrones();
  pending_.assign(n, kNoNode);
  acted_.assign(n, false);
  required_.assign(n, false);
  observed_.assign(n, false);
  wire::Envelope env;
  auto* s = env.mutable_episode_start();
  s->set_room(spec_.name);
  s->set_episode(episode_);
  s->set_seed(spec_.seed);
  for (NodeId v : task.starts) s->add_starts(v);
  for (NodeId v : task.goals) s->add_goals(v);
  s->set_max_steps(spec_.max_steps);
  spdlog::debug("room {}: episode {} starts ({} drones, {}/{} claimed)", spec_.name, episode_, n,
                NumClaimed(), spec_.num_drones);
  Broadcast(env);
  BeginStep();
}

void Room::SendObservation(DroneId d) {
  Session* owner = owner_[d];
  if (owner == nullptr) return;
  wire::Envelope env;
  auto* o = env.mutable_observation();
  o->set_room(spec_.name);
  o->set_episode(episode_);
  o->set_step(world_.step());
  o->set_drone(d);
  const auto& drones = world_.drones();
  for (DroneId i = 0; i < world_.NumDrones(); ++i) *o->add_drones() = wire::ToWire(drones[i], i);
  for (bool b : LegalActionMask(world_.graph(), drones[d])) o->add_action_mask(b);
  owner->Send(env);
  observed_[d] = true;
}

void Room::BeginStep() {
  const int n = world_.NumDrones();
  const auto& drones = world_.drones();
  bool any = false;
  for (DroneId d = 0; d < n; ++d) {
    pending_[d] = IdleAction(drones[d]);  // default: wait, or keep flying on an edge
    acted_[d] = false;
    observed_[d] = false;
    required_[d] = owner_[d] != nullptr && drones[d].Active();
    any = any || required_[d];
  }
  for (DroneId d = 0; d < n; ++d) {
    if (required_[d]) SendObservation(d);
  }
  if (!any) {
    // Nobody to wait for (every controlled drone is done): the rest wait, step at once.
    step_deadline_ = std::chrono::steady_clock::time_point::max();
    const uint64_t episode = episode_;
    const int step = world_.step();
    std::weak_ptr<bool> alive = alive_;
    asio::post(io_, [this, alive, episode, step] {
      if (alive.expired() || !running_ || episode_ != episode || world_.step() != step) return;
      Advance(false);
    });
    return;
  }
  step_deadline_ =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(spec_.step_timeout_ms);
  ArmStepTimer();
}

void Room::ArmStepTimer() {
  if (timer_armed_ || step_deadline_ == std::chrono::steady_clock::time_point::max()) return;
  timer_armed_ = true;
  step_timer_.expires_at(step_deadline_);
  std::weak_ptr<bool> alive = alive_;
  step_timer_.async_wait([this, alive](const boost::system::error_code&) {
    if (alive.expired()) return;
    timer_armed_ = false;
    OnStepTimer();
  });
}

void Room::OnStepTimer() {
  if (closed_ || !running_) return;  // the next BeginStep arms it again
  if (std::chrono::steady_clock::now() < step_deadline_) {
    ArmStepTimer();  // the step it was armed for is over; wait for the current one
    return;
  }
  Advance(/*timed_out=*/true);
}

void Room::CheckAllActed() {
  if (!running_ || advancing_) return;
  for (std::size_t d = 0; d < required_.size(); ++d) {
    if (required_[d] && !acted_[d]) return;
  }
  Advance(false);
}

void Room::OnAction(Session& session, const wire::Action& a) {
  const int32_t d = a.drone();
  if (d < 0 || d >= spec_.num_drones) {
    session.SendError(wire::DRONE_OUT_OF_RANGE, "action for drone " + std::to_string(d) +
                                                    ": room '" + spec_.name + "' has drones 0.." +
                                                    std::to_string(spec_.num_drones - 1));
    return;
  }
  if (owner_[d] != &session) {
    session.SendError(wire::NOT_YOUR_DRONE, "action for drone " + std::to_string(d) + " of room '" +
                                                spec_.name + "', which you do not control");
    return;
  }
  if (!running_ || a.episode() != episode_ || a.step() != world_.step()) {
    const std::string now =
        running_ ? "episode " + std::to_string(episode_) + " step " + std::to_string(world_.step())
                 : std::string("no episode running");
    session.SendError(wire::STALE_ACTION, "action for episode " + std::to_string(a.episode()) +
                                              " step " + std::to_string(a.step()) + " of drone " +
                                              std::to_string(d) + " ignored: the room is at " +
                                              now);
    return;
  }
  if (acted_[d]) {
    session.SendError(wire::DUPLICATE_ACTION,
                      "drone " + std::to_string(d) + " already acted at step " +
                          std::to_string(world_.step()) + "; the second action is ignored");
    return;
  }
  if (!world_.graph().ValidNode(a.target())) {
    session.SendError(wire::INVALID_NODE, "drone " + std::to_string(d) + ": target node " +
                                              std::to_string(a.target()) + " is out of range 0.." +
                                              std::to_string(world_.graph().NumNodes() - 1) +
                                              "; the drone waits");
    spdlog::warn("room {}: {} sent out-of-range node {} for drone {}", spec_.name, session.label(),
                 a.target(), d);
  }
  pending_[d] = a.target();
  acted_[d] = true;
  CheckAllActed();
}

void Room::Advance(bool timed_out) {
  if (!running_ || advancing_) return;
  advancing_ = true;
  const int n = world_.NumDrones();
  const auto& before = world_.drones();
  std::vector<wire::Event> server_events;
  for (DroneId d = 0; d < n; ++d) {
    if (!before[d].Active()) continue;
    if (required_[d] && !acted_[d]) {
      wire::Event e;
      e.set_type(wire::EVENT_TIMEOUT);
      e.set_drone(d);
      e.set_other(-1);
      e.set_node(before[d].pos.node);
      e.set_node2(-1);
      server_events.push_back(e);
      if (owner_[d] != nullptr) {
        owner_[d]->SendError(wire::STEP_TIMEOUT,
                             "drone " + std::to_string(d) + " did not act within " +
                                 std::to_string(spec_.step_timeout_ms) + " ms at step " +
                                 std::to_string(world_.step()) + "; it waited");
      }
    } else if (owner_[d] == nullptr) {
      wire::Event e;
      e.set_type(wire::EVENT_UNCONTROLLED);
      e.set_drone(d);
      e.set_other(-1);
      e.set_node(before[d].pos.node);
      e.set_node2(-1);
      server_events.push_back(e);
    }
  }
  if (timed_out) {
    spdlog::warn("room {}: step {} of episode {} timed out after {} ms; {} drone(s) waited",
                 spec_.name, world_.step(), episode_, spec_.step_timeout_ms,
                 std::count_if(server_events.begin(), server_events.end(),
                               [](const auto& e) { return e.type() == wire::EVENT_TIMEOUT; }));
  }
  StepResult r;
  try {
    r = world_.Step(pending_);
  } catch (const std::exception& e) {
    spdlog::error("room {}: World::Step failed: {}; episode {} aborted", spec_.name, e.what(),
                  episode_);
    advancing_ = false;
    EndEpisode(true);
    return;
  }
  transcript_.Add(r);
  episode_collisions_ += r.collisions;
  wire::Envelope env;
  auto* m = env.mutable_step_result();
  m->set_room(spec_.name);
  m->set_episode(episode_);
  m->set_step(r.step);
  m->set_team_reward(r.team_reward);
  for (double x : r.rewards) m->add_rewards(x);
  for (const auto& e : r.events) *m->add_events() = wire::ToWire(e);
  for (const auto& e : server_events) *m->add_events() = e;
  m->set_collisions(r.collisions);
  m->set_terminated(r.terminated);
  m->set_truncated(r.truncated);
  for (NodeId a : pending_) m->add_actions(a);
  const auto& after = world_.drones();
  for (DroneId i = 0; i < n; ++i) *m->add_drones() = wire::ToWire(after[i], i);
  Broadcast(env);
  advancing_ = false;
  if (world_.done()) {
    EndEpisode(false);
  } else {
    BeginStep();
  }
}

void Room::EndEpisode(bool aborted) {
  if (!running_) return;
  running_ = false;
  step_deadline_ = std::chrono::steady_clock::time_point::max();
  wire::Envelope env;
  auto* e = env.mutable_episode_end();
  e->set_room(spec_.name);
  e->set_episode(episode_);
  e->set_steps(world_.step());
  e->set_num_drones(world_.NumDrones());
  e->set_arrived(world_.arrived());
  e->set_team_cost(world_.team_cost());
  e->set_collisions(world_.total_collisions());
  e->set_terminated(world_.terminated());
  e->set_truncated(world_.truncated());
  e->set_aborted(aborted);
  e->set_transcript_hash(transcript_.value());
  Broadcast(env);
  spdlog::info("room {}: episode {} {}: {} steps, {}/{} arrived, team cost {}, {} collision(s){}",
               spec_.name, episode_,
               aborted ? "aborted" : (world_.terminated() ? "terminated" : "truncated"),
               world_.step(), world_.arrived(), world_.NumDrones(), world_.team_cost(),
               world_.total_collisions(), world_.truncated() ? " (max steps)" : "");
  ++episode_;
  ++episodes_finished_;
  if (aborted) started_once_ = false;  // wait for a full room again
  if (closed_) return;
  if (spec_.max_episodes > 0 && episode_ >= spec_.max_episodes) {
    Close("finished " + std::to_string(episode_) + " episode(s)");
    return;
  }
  ScheduleNextEpisode();
}

void Room::ScheduleNextEpisode() {
  std::weak_ptr<bool> alive = alive_;
  asio::post(io_, [this, alive] {
    if (!alive.expired()) MaybeStartEpisode();
  });
}

void Room::RelayPolicyUpdate(Session& from, const wire::PolicyUpdate& update) {
  wire::Envelope env;
  *env.mutable_policy_update() = update;
  env.mutable_policy_update()->set_from(from.name());
  int relayed = 0;
  for (auto& m : members_) {
    if (m.get() == &from) continue;
    m->Send(env);
    ++relayed;
  }
  spdlog::info("room {}: {} sent policy update format={} version={} ({} bytes), relayed to {}",
               spec_.name, from.label(), update.format(), update.version(), update.data().size(),
               relayed);
}

void Room::RelayPolicyReport(Session& from, const wire::PolicyReport& report) {
  wire::Envelope env;
  *env.mutable_policy_report() = report;
  env.mutable_policy_report()->set_from(from.name());
  for (auto& m : members_) {
    if (m.get() != &from) m->Send(env);
  }
  spdlog::info("room {}: {} holds policy format={} version={} accepted={}{}", spec_.name,
               from.label(), report.format(), report.version(), report.accepted(),
               report.detail().empty() ? "" : " (" + report.detail() + ")");
}

void Room::Close(const std::string& reason) {
  if (closed_) return;
  closed_ = true;
  if (running_) EndEpisode(true);
  step_timer_.cancel();
  std::fill(owner_.begin(), owner_.end(), nullptr);
  wire::Envelope env;
  env.mutable_room_closed()->set_room(spec_.name);
  env.mutable_room_closed()->set_reason(reason);
  Broadcast(env);
  spdlog::info("room {}: closed ({})", spec_.name, reason);
}

}  // namespace skylane::server
