#include "server/room.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "common/drp/drp_rules.h"

namespace skylane::server {

namespace asio = boost::asio;

Room::Room(asio::io_context& io, RoomSpec spec, Map map, Options options)
    : strand_(asio::make_strand(io)),
      options_(options),
      map_(std::move(map)),
      map_message_(wire::ToWire(*map_.graph, map_.name)),
      lockstep_(std::move(spec), map_.graph, *this, options.evict_after_timeouts),
      configured_world_(lockstep_.world()),
      step_timer_(strand_) {
  Publish(true);
}

Room::~Room() = default;

wire::RoomInfo Room::Info() const {
  std::lock_guard<std::mutex> lock(claims_mutex_);
  return wire::RoomInfoMessage(spec(), claims_, episode_.load(), running_.load(), closed_.load());
}

void Room::Publish(bool claims) {
  running_ = lockstep_.running();
  closed_ = lockstep_.closed();
  num_members_ = members_.size();
  episode_ = lockstep_.episode();
  step_ = lockstep_.world().step();
  if (claims) {
    std::lock_guard<std::mutex> lock(claims_mutex_);
    claims_ = lockstep_.claimed();
  }
}

void Room::Touch() { last_activity_ = std::chrono::steady_clock::now().time_since_epoch().count(); }

Participant* Room::Member(ParticipantId id) const {
  for (const auto& m : members_) {
    if (m->participant_id() == id) return m.get();
  }
  return nullptr;
}

bool Room::HasMember(ParticipantId id) const { return Member(id) != nullptr; }

void Room::Broadcast(const wire::Envelope& message, const Participant* except) {
  if (members_.empty()) return;
  const wire::Frame frame = wire::MakeFrame(message);
  const auto members = members_;  // a member may leave while we send
  for (auto& m : members) {
    if (m.get() != except) m->SendFrame(frame);
  }
}

void Room::Join(const std::shared_ptr<Participant>& member) {
  if (!HasMember(member->participant_id())) members_.push_back(member);
  Publish(false);
  spdlog::info("room {}: {} joined ({} members)", name(), member->label(), members_.size());
}

void Room::Leave(Participant& member, const std::string& reason) {
  const ParticipantId id = member.participant_id();
  const std::string label = member.label();
  // Keep the member alive while the lockstep may still call back into it.
  std::shared_ptr<Participant> keep;
  for (auto& m : members_) {
    if (m.get() == &member) keep = m;
  }
  members_.erase(std::remove_if(members_.begin(), members_.end(),
                                [&](const auto& m) { return m.get() == &member; }),
                 members_.end());
  swarm_.erase(id);
  const auto drones = lockstep_.Leave(id);
  Publish(true);
  spdlog::info("room {}: {} left ({}), released {} drone(s); {} members", name(), label, reason,
               drones.size(), members_.size());
}

void Room::SendClaimed(Participant& member, const std::vector<DroneId>& drones) {
  wire::Envelope env;
  auto* claimed = env.mutable_claimed();  // set even when no drone is left
  for (DroneId d : drones) claimed->add_drones(d);
  member.Send(env);
}

void Room::Claim(Participant& member, const wire::ClaimDrones& claim) {
  const std::vector<DroneId> ids(claim.drones().begin(), claim.drones().end());
  const auto out = lockstep_.Claim(member.participant_id(), ids, claim.count());
  if (!out.ok()) {
    std::string message = out.message;
    if (out.code == wire::DRONE_TAKEN && out.holder != kNobody) {
      if (Participant* holder = Member(out.holder)) message += " (" + holder->label() + ")";
    }
    member.SendError(out.code, message);
    return;
  }
  spdlog::info("room {}: {} claimed drone(s) {}; {}/{} claimed", name(), member.label(),
               fmt::join(out.added, ","), lockstep_.NumClaimed(), spec().num_drones);
  // Minor 4: every claim sets how this member gets observations (older clients: per drone).
  const wire::ObservationMode mode =
      member.protocol_minor() >= 4 ? claim.observations() : wire::OBSERVE_PER_DRONE;
  if (mode == wire::OBSERVE_PER_DRONE) {
    swarm_.erase(member.participant_id());
  } else {
    swarm_[member.participant_id()].cursor.mode = mode;
  }
  SendClaimed(member, out.drones);  // before the episode start or the observation it causes
  Publish(true);
  lockstep_.StartFlying(member.participant_id(), out.added);
}

void Room::Release(Participant& member, const wire::ReleaseDrones& release) {
  const std::vector<DroneId> ids(release.drones().begin(), release.drones().end());
  const auto out = lockstep_.Release(member.participant_id(), ids);
  if (!out.ok()) {
    member.SendError(out.code, out.message);
    return;
  }
  Publish(true);
  SendClaimed(member, out.drones);
}

void Room::OnAction(Participant& member, const wire::Action& a) {
  const auto out =
      lockstep_.Act(member.participant_id(), a.drone(), a.episode(), a.step(), a.target());
  if (lockstep_.episode() != episode_.load(std::memory_order_relaxed)) Publish(false);
  if (!out.ok()) {
    member.SendError(out.code, out.message);
    if (out.code == wire::INVALID_NODE) {
      spdlog::warn("room {}: {} sent out-of-range node {} for drone {}", name(), member.label(),
                   a.target(), a.drone());
    }
  }
}

void Room::OnEpisodeStart(uint64_t episode, const Task& task) {
  Touch();
  Publish(false);
  Broadcast(wire::EpisodeStartMessage(spec(), episode, task));
  std::lock_guard<std::recursive_mutex> lock(observers_mutex_);
  for (RoomObserver* o : observers_) o->OnRoomEpisodeStart(*this, episode, task);
}

void Room::OnObservationDue(DroneId drone, ParticipantId owner) {
  if (auto it = swarm_.find(owner); it != swarm_.end()) {
    it->second.due.push_back(drone);  // sent in OnStepReady, in its one SwarmObservation
    return;
  }
  if (Participant* p = Member(owner)) {
    p->Send(wire::ObservationMessage(name(), lockstep_.episode(), lockstep_.world(), drone,
                                     lockstep_.claimed()));
  }
}

std::vector<wire::DroneActions> Room::Acting(std::vector<DroneId>& due) const {
  std::sort(due.begin(), due.end());
  std::vector<wire::DroneActions> acting(due.size());
  std::vector<NodeId> legal;
  for (std::size_t i = 0; i < due.size(); ++i) {
    acting[i].set_drone(due[i]);
    wire::LegalActionList(lockstep_.world(), due[i], &legal);
    for (NodeId v : legal) acting[i].add_legal(v);
  }
  due.clear();
  return acting;
}

void Room::OnStepReady(ParticipantId only) {
  if (swarm_.empty()) return;
  const World& world = lockstep_.world();
  if (only != kNobody) {  // a claim joined the running step: fresh views, for it alone
    auto it = swarm_.find(only);
    Participant* p = Member(only);
    if (it == swarm_.end() || p == nullptr || it->second.due.empty()) return;
    p->SendFrame(frames_.MakeFresh(it->second.cursor, name(), lockstep_.episode(), world,
                                   lockstep_.claimed(), Acting(it->second.due)));
    return;
  }
  frames_.Update(name(), lockstep_.episode(), world.step(),
                 /*deltas=*/DrpEpisodeOf(world) == nullptr, world, lockstep_.claimed());
  const auto members = members_;  // a member may leave while we send
  for (const auto& m : members) {
    auto it = swarm_.find(m->participant_id());
    if (it == swarm_.end()) continue;
    m->SendFrame(frames_.Make(it->second.cursor, Acting(it->second.due)));
  }
}

void Room::Resync(Participant& member) {
  auto it = swarm_.find(member.participant_id());
  if (it == swarm_.end()) {
    member.SendError(wire::UNEXPECTED_MESSAGE,
                     "SwarmResync needs swarm observations (ClaimDrones.observations "
                     "OBSERVE_SWARM or OBSERVE_SWARM_DELTAS, protocol minor >= 4)");
    return;
  }
  wire::SwarmCursor& cursor = it->second.cursor;
  cursor.resync = true;  // the next frame is full in any case
  const World& world = lockstep_.world();
  if (!lockstep_.running() ||
      (cursor.answered_episode == lockstep_.episode() && cursor.answered_step == world.step())) {
    return;  // at most one answer per step; the next step's frame is full
  }
  std::vector<DroneId> due;
  for (DroneId d : lockstep_.DronesOf(member.participant_id())) {
    if (lockstep_.Awaiting(d)) due.push_back(d);
  }
  if (due.empty()) return;
  cursor.answered_episode = lockstep_.episode();
  cursor.answered_step = world.step();
  if (frames_.has_step() && frames_.episode() == lockstep_.episode() &&
      frames_.step() == world.step()) {
    member.SendFrame(frames_.Make(cursor, Acting(due)));
  } else {
    member.SendFrame(frames_.MakeFresh(cursor, name(), lockstep_.episode(), world,
                                       lockstep_.claimed(), Acting(due)));
  }
}

void Room::OnStepTimeout(DroneId drone, ParticipantId owner) {
  if (Participant* p = Member(owner)) {
    p->SendError(wire::STEP_TIMEOUT, "drone " + std::to_string(drone) + " did not act within " +
                                         std::to_string(spec().step_timeout_ms) + " ms at step " +
                                         std::to_string(lockstep_.world().step()) + "; it waited");
  }
}

void Room::OnEvicted(ParticipantId owner, const std::vector<DroneId>& /*drones*/, int timeouts) {
  if (Participant* p = Member(owner)) {
    p->SendError(wire::EVICTED, "your drone(s) missed " + std::to_string(timeouts) +
                                    " steps in a row and were released; claim again to fly");
    SendClaimed(*p, {});
  }
  Publish(true);
}

void Room::OnStepResult(const StepResult& result, const std::vector<wire::Event>& server_events,
                        const std::vector<NodeId>& applied) {
  Touch();
  step_ = lockstep_.world().step();
  if (swarm_.empty()) {
    Broadcast(wire::StepResultMessage(name(), lockstep_.episode(), result, server_events, applied,
                                      lockstep_.world()));
  } else {  // swarm members get it without the drones (their SwarmObservation follows)
    wire::Frame full, lean;
    const auto members = members_;
    for (const auto& m : members) {
      const bool swarm = swarm_.count(m->participant_id()) > 0;
      wire::Frame& frame = swarm ? lean : full;
      if (!frame) {
        frame = wire::MakeFrame(wire::StepResultMessage(
            name(), lockstep_.episode(), result, server_events, applied, lockstep_.world(), swarm));
      }
      m->SendFrame(frame);
    }
  }
  std::lock_guard<std::recursive_mutex> lock(observers_mutex_);
  for (RoomObserver* o : observers_) o->OnRoomStep(*this, applied, result);
}

void Room::OnEpisodeEnd(uint64_t episode, bool aborted, uint64_t transcript_hash) {
  Touch();
  running_ = false;
  Broadcast(wire::EpisodeEndMessage(name(), episode, lockstep_.world(), aborted, transcript_hash));
  std::lock_guard<std::recursive_mutex> lock(observers_mutex_);
  for (RoomObserver* o : observers_) o->OnRoomEpisodeEnd(*this, episode, aborted);
}

void Room::OnDeadlineSet() { ArmStepTimer(); }

void Room::ArmStepTimer() {
  const auto deadline = lockstep_.deadline();
  if (timer_armed_ || deadline == Lockstep::Clock::time_point::max()) return;
  timer_armed_ = true;
  step_timer_.expires_at(deadline);
  step_timer_.async_wait([weak = weak_from_this()](const boost::system::error_code&) {
    const auto self = weak.lock();
    if (!self) return;
    self->timer_armed_ = false;
    if (!self->lockstep_.OnDeadline()) self->ArmStepTimer();
    self->Publish(false);
  });
}

// Posted to the room's own strand: it runs after the handler that asked, in order with the
// drain's close of the room (Drain::OnRoomEpisodeEnd posts there first).
void Room::ScheduleIdleStep(uint64_t episode, int step) {
  Run([episode, step](Room& room) {
    room.lockstep_.StepIfNobodyWaits(episode, step);
    room.Publish(false);
  });
}

void Room::ScheduleNextEpisode() {
  Run([](Room& room) {
    room.lockstep_.MaybeStartEpisode();
    room.Publish(false);
  });
}

void Room::OnFinished(uint64_t episodes) {
  Close("finished " + std::to_string(episodes) + " episode(s)");
}

void Room::RelayPolicyUpdate(Participant& from, const wire::PolicyUpdate& update) {
  if (from.role() != wire::ROLE_LEARNER) {
    from.SendError(wire::NOT_ALLOWED,
                   "only a learner (Hello.role ROLE_LEARNER) may send a policy "
                   "update; it was not relayed");
    return;
  }
  if (update.data().size() > options_.max_policy_bytes) {
    from.SendError(wire::NOT_ALLOWED, "a policy update of " + std::to_string(update.data().size()) +
                                          " bytes exceeds the limit of " +
                                          std::to_string(options_.max_policy_bytes) +
                                          "; it was not relayed");
    return;
  }
  wire::Envelope env;
  *env.mutable_policy_update() = update;
  env.mutable_policy_update()->set_from(from.name());
  Broadcast(env, &from);
  spdlog::info("room {}: {} sent policy update format={} version={} ({} bytes), relayed to {}",
               name(), from.label(), update.format(), update.version(), update.data().size(),
               members_.size() - (HasMember(from.participant_id()) ? 1 : 0));
}

void Room::RelayPolicyReport(Participant& from, const wire::PolicyReport& report) {
  wire::Envelope env;
  *env.mutable_policy_report() = report;
  env.mutable_policy_report()->set_from(from.name());
  Broadcast(env, &from);
  spdlog::info("room {}: {} holds policy format={} version={} accepted={}{}", name(), from.label(),
               report.format(), report.version(), report.accepted(),
               report.detail().empty() ? "" : " (" + report.detail() + ")");
}

void Room::Close(const std::string& reason) {
  if (lockstep_.closed()) return;
  lockstep_.Close();
  Publish(true);
  step_timer_.cancel();
  wire::Envelope env;
  env.mutable_room_closed()->set_room(name());
  env.mutable_room_closed()->set_reason(reason);
  Broadcast(env);
  spdlog::info("room {}: closed ({})", name(), reason);
  std::lock_guard<std::recursive_mutex> lock(observers_mutex_);
  const auto observers = observers_;  // an observer may remove itself
  for (RoomObserver* o : observers) o->OnRoomClosed(*this, reason);
}

void Room::SayGoodbye(const std::string& reason, const std::string& why) {
  wire::Envelope bye;
  bye.mutable_goodbye()->set_reason(reason);
  const auto members = members_;  // a member leaves as it disconnects
  for (auto& m : members) {
    m->Send(bye);
    m->Disconnect(why);
  }
}

void Room::AddObserver(RoomObserver* observer) {
  std::lock_guard<std::recursive_mutex> lock(observers_mutex_);
  if (std::find(observers_.begin(), observers_.end(), observer) == observers_.end())
    observers_.push_back(observer);
}

void Room::RemoveObserver(RoomObserver* observer) {
  std::lock_guard<std::recursive_mutex> lock(observers_mutex_);
  observers_.erase(std::remove(observers_.begin(), observers_.end(), observer), observers_.end());
}

}  // namespace skylane::server
