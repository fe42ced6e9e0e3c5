#include "server/lockstep.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "common/core/rules.h"
#include "common/drp/world_factory.h"

namespace skylane::server {

Lockstep::Lockstep(RoomSpec spec, std::shared_ptr<const Graph> graph, LockstepListener& listener,
                   uint32_t evict_after, std::function<Clock::time_point()> clock)
    : spec_(std::move(spec)),
      paths_(spec_.lifelong ? std::make_shared<const ShortestPaths>(graph) : nullptr),
      world_(spec_.lifelong
                 ? MakeLifelongWorld(paths_, RoomWorldConfig(spec_), RoomLifelongConfig(spec_, 0))
                 : MakeWorld(std::move(graph), RoomWorldConfig(spec_), RoomDrpConfig(spec_))),
      listener_(listener),
      evict_after_(evict_after),
      clock_(std::move(clock)),
      log_(spec_.name, clock_),
      owner_(spec_.num_drones, kNobody),
      missed_(spec_.num_drones, 0) {}

std::vector<bool> Lockstep::claimed() const {
  std::vector<bool> out;
  for (ParticipantId o : owner_) out.push_back(o != kNobody);
  return out;
}

int Lockstep::NumClaimed() const {
  return static_cast<int>(
      std::count_if(owner_.begin(), owner_.end(), [](ParticipantId o) { return o != kNobody; }));
}

std::vector<DroneId> Lockstep::DronesOf(ParticipantId who) const {
  std::vector<DroneId> out;
  for (DroneId d = 0; d < static_cast<DroneId>(owner_.size()); ++d) {
    if (owner_[d] == who && who != kNobody) out.push_back(d);
  }
  return out;
}

bool Lockstep::Awaiting(DroneId d) const {
  return running_ && d >= 0 && d < static_cast<DroneId>(required_.size()) && required_[d] &&
         !acted_[d];
}

void Lockstep::ReleaseDrone(DroneId d) {
  owner_[d] = kNobody;
  missed_[d] = 0;
  if (d < static_cast<DroneId>(required_.size())) required_[d] = false;
}

LockstepOutcome Lockstep::Claim(ParticipantId who, const std::vector<DroneId>& ids, int count) {
  LockstepOutcome out;
  if (closed_) {
    out.code = wire::UNKNOWN_ROOM;
    out.message = "room '" + spec_.name + "' is closed";
    return out;
  }
  std::vector<DroneId> wanted;
  if (!ids.empty()) {
    for (DroneId d : ids) {
      if (d < 0 || d >= spec_.num_drones) {
        out.code = wire::DRONE_OUT_OF_RANGE;
        out.message = "drone " + std::to_string(d) + " is out of range: room '" + spec_.name +
                      "' has drones 0.." + std::to_string(spec_.num_drones - 1);
        return out;
      }
      if (owner_[d] != kNobody && owner_[d] != who) {
        out.code = wire::DRONE_TAKEN;
        out.message = "drone " + std::to_string(d) + " of room '" + spec_.name +
                      "' is controlled by another client";
        out.holder = owner_[d];
        return out;
      }
      wanted.push_back(d);
    }
  } else {
    if (count < 1) {
      out.code = wire::DRONE_OUT_OF_RANGE;
      out.message =
          "ClaimDrones needs drone indices or a count >= 1, got count " + std::to_string(count);
      return out;
    }
    for (DroneId d = 0; d < spec_.num_drones && static_cast<int>(wanted.size()) < count; ++d) {
      if (owner_[d] == kNobody) wanted.push_back(d);
    }
    if (static_cast<int>(wanted.size()) < count) {
      out.code = wire::DRONE_TAKEN;
      out.message = "room '" + spec_.name + "' has only " + std::to_string(wanted.size()) +
                    " free drone(s), " + std::to_string(count) + " requested";
      return out;
    }
  }
  for (DroneId d : wanted) {
    owner_[d] = who;
    missed_[d] = 0;
  }
  out.drones = DronesOf(who);
  out.added = wanted;
  return out;
}

void Lockstep::StartFlying(ParticipantId who, const std::vector<DroneId>& drones) {
  if (closed_) return;
  if (!running_) {
    MaybeStartEpisode();
    return;
  }
  // Join the current step at once if the drone still has to act.
  bool joined = false;
  for (DroneId d : drones) {
    if (d < 0 || d >= world_.NumDrones() || owner_[d] != who) continue;
    if (world_.drones()[d].Active() && !acted_[d] && !required_[d]) {
      required_[d] = true;
      listener_.OnObservationDue(d, who);
      joined = true;
    }
  }
  if (joined) listener_.OnStepReady(who);
}

LockstepOutcome Lockstep::Release(ParticipantId who, const std::vector<DroneId>& ids) {
  LockstepOutcome out;
  for (DroneId d : ids) {
    if (d < 0 || d >= spec_.num_drones || owner_[d] != who) {
      out.code = wire::NOT_YOUR_DRONE;
      out.message = "cannot release drone " + std::to_string(d) + ": not yours";
      return out;
    }
  }
  for (DroneId d : ids) ReleaseDrone(d);
  out.drones = DronesOf(who);
  if (running_) {
    if (NumClaimed() == 0) {
      EndEpisode(true);
    } else {
      CheckAllActed();
    }
  }
  return out;
}

std::vector<DroneId> Lockstep::Leave(ParticipantId who) {
  const auto drones = DronesOf(who);
  for (DroneId d : drones) ReleaseDrone(d);
  if (running_ && !drones.empty()) {
    if (NumClaimed() == 0) {
      spdlog::warn("room {}: no controller left; episode {} aborted", spec_.name, episode_);
      EndEpisode(/*aborted=*/true);
    } else {
      CheckAllActed();
    }
  }
  return drones;
}

void Lockstep::MaybeStartEpisode() {
  if (closed_ || running_) return;
  const int claimed = NumClaimed();
  // The first episode waits for every drone to be claimed; afterwards any controller keeps the
  // room going (unclaimed drones wait in place).
  if (claimed == spec_.num_drones || (started_once_ && claimed > 0)) StartEpisode();
}

void Lockstep::StartEpisode() {
  const Task task = spec_.starts.empty() ? GenerateTask(world_.graph().NumNodes(), spec_.num_drones,
                                                        spec_.seed, episode_)
                                         : Task{spec_.starts, spec_.goals};
  if (spec_.lifelong) {  // each episode its own seeded order stream
    world_ = MakeLifelongWorld(paths_, world_.config(), RoomLifelongConfig(spec_, episode_));
  }
  world_.Reset(task);
  running_ = true;
  started_once_ = true;
  transcript_ = wire::TranscriptHash{};
  const int n = world_.NumDrones();
  pending_.assign(n, kNoNode);
  acted_.assign(n, false);
  required_.assign(n, false);
  spdlog::debug("room {}: episode {} starts ({} drones, {}/{} claimed)", spec_.name, episode_, n,
                NumClaimed(), spec_.num_drones);
  listener_.OnEpisodeStart(episode_, task);
  BeginStep();
}

void Lockstep::BeginStep() {
  const int n = world_.NumDrones();
  const auto& drones = world_.drones();
  bool any = false;
  for (DroneId d = 0; d < n; ++d) {
    pending_[d] = IdleAction(drones[d]);  // default: wait, or keep flying on an edge
    acted_[d] = false;
    required_[d] = owner_[d] != kNobody && drones[d].Active();
    any = any || required_[d];
  }
  for (DroneId d = 0; d < n; ++d) {
    if (required_[d]) listener_.OnObservationDue(d, owner_[d]);
  }
  listener_.OnStepReady(kNobody);
  if (!running_) return;  // a listener call ended the episode
  if (!any) {
    // Nobody to wait for (every controlled drone is done): the rest wait, step soon.
    deadline_ = Clock::time_point::max();
    listener_.ScheduleIdleStep(episode_, world_.step());
    return;
  }
  deadline_ = clock_() + std::chrono::milliseconds(spec_.step_timeout_ms);
  listener_.OnDeadlineSet();
}

void Lockstep::StepIfNobodyWaits(uint64_t episode, int step) {
  if (!running_ || episode_ != episode || world_.step() != step) return;
  for (std::size_t d = 0; d < required_.size(); ++d) {
    if (required_[d] && !acted_[d]) return;
  }
  Advance(false);
}

bool Lockstep::OnDeadline() {
  if (closed_ || !running_) return true;  // the next BeginStep sets a new deadline
  if (clock_() < deadline_) return false;
  Advance(/*timed_out=*/true);
  return true;
}

void Lockstep::CheckAllActed() {
  if (!running_ || advancing_) return;
  for (std::size_t d = 0; d < required_.size(); ++d) {
    if (required_[d] && !acted_[d]) return;
  }
  Advance(false);
}

LockstepOutcome Lockstep::Act(ParticipantId who, DroneId d, uint64_t episode, int step,
                              NodeId target) {
  LockstepOutcome out;
  if (d < 0 || d >= spec_.num_drones) {
    out.code = wire::DRONE_OUT_OF_RANGE;
    out.message = "action for drone " + std::to_string(d) + ": room '" + spec_.name +
                  "' has drones 0.." + std::to_string(spec_.num_drones - 1);
    return out;
  }
  if (owner_[d] != who) {
    out.code = wire::NOT_YOUR_DRONE;
    out.message = "action for drone " + std::to_string(d) + " of room '" + spec_.name +
                  "', which you do not control";
    return out;
  }
  if (!running_ || episode != episode_ || step != world_.step()) {
    const std::string now =
        running_ ? "episode " + std::to_string(episode_) + " step " + std::to_string(world_.step())
                 : std::string("no episode running");
    out.code = wire::STALE_ACTION;
    out.message = "action for episode " + std::to_string(episode) + " step " +
                  std::to_string(step) + " of drone " + std::to_string(d) +
                  " ignored: the room is at " + now;
    return out;
  }
  if (acted_[d]) {
    out.code = wire::DUPLICATE_ACTION;
    out.message = "drone " + std::to_string(d) + " already acted at step " +
                  std::to_string(world_.step()) + "; the second action is ignored";
    return out;
  }
  if (!world_.graph().ValidNode(target)) {
    out.code = wire::INVALID_NODE;
    out.message = "drone " + std::to_string(d) + ": target node " + std::to_string(target) +
                  " is out of range 0.." + std::to_string(world_.graph().NumNodes() - 1) +
                  "; the drone waits";
  }
  missed_[d] = 0;
  pending_[d] = target;
  acted_[d] = true;
  CheckAllActed();
  return out;
}

void Lockstep::Advance(bool timed_out) {
  if (!running_ || advancing_) return;
  advancing_ = true;
  const int n = world_.NumDrones();
  const auto& before = world_.drones();
  std::vector<wire::Event> server_events;
  std::vector<ParticipantId> to_evict;
  int waited = 0;
  for (DroneId d = 0; d < n; ++d) {
    if (!before[d].Active()) continue;
    if (required_[d] && !acted_[d]) {
      server_events.push_back(wire::ServerEvent(wire::EVENT_TIMEOUT, d, before[d].pos.node));
      ++waited;
      if (owner_[d] != kNobody) {
        listener_.OnStepTimeout(d, owner_[d]);
        if (evict_after_ > 0 && ++missed_[d] >= static_cast<int>(evict_after_) &&
            std::find(to_evict.begin(), to_evict.end(), owner_[d]) == to_evict.end()) {
          to_evict.push_back(owner_[d]);
        }
      }
    } else if (owner_[d] == kNobody) {
      server_events.push_back(wire::ServerEvent(wire::EVENT_UNCONTROLLED, d, before[d].pos.node));
    }
  }
  if (timed_out) {
    spdlog::warn("room {}: step {} of episode {} timed out after {} ms; {} drone(s) waited",
                 spec_.name, world_.step(), episode_, spec_.step_timeout_ms, waited);
  }
  std::vector<NodeId> applied(n);
  for (DroneId d = 0; d < n; ++d)
    applied[d] = AppliedAction(world_.graph(), before[d], pending_[d]);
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
  listener_.OnStepResult(r, server_events, applied);
  advancing_ = false;
  for (ParticipantId who : to_evict) {
    const int missed = static_cast<int>(evict_after_);
    const auto drones = DronesOf(who);
    for (DroneId d : drones) ReleaseDrone(d);
    spdlog::warn("room {}: participant {} missed {} steps in a row; its {} drone(s) released",
                 spec_.name, who, missed, drones.size());
    listener_.OnEvicted(who, drones, missed);
  }
  if (!running_) return;  // a listener call ended the episode
  if (world_.done()) {
    listener_.OnStepReady(kNobody);  // the last state, for the swarm frames
    if (running_) EndEpisode(false);
  } else if (NumClaimed() == 0) {
    EndEpisode(true);
  } else {
    BeginStep();
  }
}

void Lockstep::EndEpisode(bool aborted) {
  if (!running_) return;
  running_ = false;
  deadline_ = Clock::time_point::max();
  listener_.OnEpisodeEnd(episode_, aborted, transcript_.value());
  log_.Add({.index = episode_,
            .aborted = aborted,
            .terminated = world_.terminated(),
            .truncated = world_.truncated(),
            .steps = world_.step(),
            .arrived = world_.arrived(),
            .drones = world_.NumDrones(),
            .team_cost = world_.team_cost(),
            .collisions = world_.total_collisions()});
  ++episode_;
  ++episodes_finished_;
  if (aborted) started_once_ = false;  // wait for a full room again
  if (closed_) return;
  if (spec_.max_episodes > 0 && episode_ >= spec_.max_episodes) {
    listener_.OnFinished(episode_);
    return;
  }
  listener_.ScheduleNextEpisode();
}

void Lockstep::Close() {
  if (closed_) return;
  closed_ = true;
  if (running_) EndEpisode(true);
  log_.Flush();
  for (DroneId d = 0; d < spec_.num_drones; ++d) ReleaseDrone(d);
  deadline_ = Clock::time_point::max();
}

}  // namespace skylane::server
