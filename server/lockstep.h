// A room's lockstep without sockets: drone claims, who must act, step deadlines, World::Step.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/paths/shortest_paths.h"
#include "proto/messages.h"
#include "proto/room_spec.h"
#include "proto/wire.h"
#include "server/episode_log.h"

namespace skylane::server {

// Who controls a drone: a participant's id (never 0); kNobody = uncontrolled.
using ParticipantId = uint64_t;
constexpr ParticipantId kNobody = 0;

// What the lockstep tells its adapter (the Room): messages to send and work to schedule.
class LockstepListener {
 public:
  virtual ~LockstepListener() = default;
  virtual void OnEpisodeStart(uint64_t episode, const Task& task) = 0;
  // `drone`'s controller `owner` must be sent this step's observation.
  virtual void OnObservationDue(DroneId drone, ParticipantId owner) = 0;
  // Every observation of the step is due (after BeginStep's OnObservationDue calls), or the
  // episode's last step was taken (the world is done, nobody acts): the moment a connection in a
  // swarm mode gets its one SwarmObservation of the step. `only` != kNobody: a claim of `only`
  // joined the running step (its OnObservationDue calls came just before), for it alone.
  virtual void OnStepReady(ParticipantId only) { (void)only; }
  // `owner` did not act for `drone` within the step timeout; the drone waited.
  virtual void OnStepTimeout(DroneId drone, ParticipantId owner) = 0;
  // `owner` missed `timeouts` steps in a row and lost its drones (they are uncontrolled now).
  virtual void OnEvicted(ParticipantId owner, const std::vector<DroneId>& drones, int timeouts) = 0;
  // A step happened: the world's result, the server's events (EVENT_TIMEOUT, EVENT_UNCONTROLLED)
  // and the targets the world applied.
  virtual void OnStepResult(const StepResult& result, const std::vector<wire::Event>& server_events,
                            const std::vector<NodeId>& applied) = 0;
  virtual void OnEpisodeEnd(uint64_t episode, bool aborted, uint64_t transcript_hash) = 0;
  // A new step began with a deadline (`deadline()`); arm a timer that calls OnDeadline.
  virtual void OnDeadlineSet() = 0;
  // Call StepIfNobodyWaits(episode, step) soon (not from inside this call).
  virtual void ScheduleIdleStep(uint64_t episode, int step) = 0;
  // Call MaybeStartEpisode() soon (not from inside this call).
  virtual void ScheduleNextEpisode() = 0;
  // max_episodes episodes ran: close the room.
  virtual void OnFinished(uint64_t episodes) = 0;
};

// The answer to a claim, release or action: code ERROR_NONE or the error to send.
struct LockstepOutcome {
  wire::ErrorCode code = wire::ERROR_NONE;
  std::string message;
  std::vector<DroneId> drones;     // the caller's drones afterwards (claim, release)
  std::vector<DroneId> added;      // claim: the drones it just got
  ParticipantId holder = kNobody;  // DRONE_TAKEN: who holds the drone
  bool ok() const { return code == wire::ERROR_NONE; }
};

class Lockstep {
 public:
  using Clock = std::chrono::steady_clock;

  // `spec.max_steps` and `spec.step_timeout_ms` resolved (non-zero). `evict_after` consecutive
  // step timeouts of one participant release its drones (0 = never). `clock` is injectable for
  // tests.
  Lockstep(RoomSpec spec, std::shared_ptr<const Graph> graph, LockstepListener& listener,
           uint32_t evict_after = 0, std::function<Clock::time_point()> clock = Clock::now);

  const RoomSpec& spec() const { return spec_; }
  const World& world() const { return world_; }
  bool running() const { return running_; }
  bool closed() const { return closed_; }
  uint64_t episode() const { return episode_; }  // current (or next) episode index
  uint64_t episodes_finished() const { return episodes_finished_; }
  std::vector<bool> claimed() const;
  int NumClaimed() const;
  ParticipantId owner(DroneId d) const { return owner_[d]; }
  std::vector<DroneId> DronesOf(ParticipantId who) const;
  // Whether `d` must act before the step can advance (controlled, active, not yet acted).
  bool Awaiting(DroneId d) const;
  // The current step's deadline; time_point::max() when no step waits.
  Clock::time_point deadline() const { return deadline_; }

  // Claims these drones (`ids` non-empty) or `count` free ones (ids empty). Sends nothing: answer
  // the claim, then call StartFlying with `added`.
  LockstepOutcome Claim(ParticipantId who, const std::vector<DroneId>& ids, int count);
  // Newly claimed drones join the current step (their observation is due), or the episode starts
  // when the room is now full enough.
  void StartFlying(ParticipantId who, const std::vector<DroneId>& drones);
  LockstepOutcome Release(ParticipantId who, const std::vector<DroneId>& ids);
  // Releases every drone of `who` (it left); returns them.
  std::vector<DroneId> Leave(ParticipantId who);
  LockstepOutcome Act(ParticipantId who, DroneId drone, uint64_t episode, int step, NodeId target);

  // Starts an episode when every drone is claimed (the first one) or anyone controls a drone.
  void MaybeStartEpisode();
  // The timer fired: advances when the deadline has passed; returns false when it has not (the
  // step it was armed for is over: arm again for deadline()).
  bool OnDeadline();
  // Advances a step nobody waits for (scheduled through ScheduleIdleStep).
  void StepIfNobodyWaits(uint64_t episode, int step);
  // Ends a running episode (aborted), releases every drone, refuses everything from now on.
  void Close();

 private:
  void StartEpisode();
  void BeginStep();
  void CheckAllActed();
  void Advance(bool timed_out);
  void EndEpisode(bool aborted);
  void ReleaseDrone(DroneId d);

  RoomSpec spec_;
  std::shared_ptr<const ShortestPaths> paths_;  // lifelong rooms: the assignment's distances
  World world_;
  LockstepListener& listener_;
  uint32_t evict_after_;
  std::function<Clock::time_point()> clock_;
  EpisodeLog log_;  // one line per few seconds, not per episode
  Clock::time_point deadline_ = Clock::time_point::max();

  std::vector<ParticipantId> owner_;  // per drone slot
  std::vector<int> missed_;           // consecutive step timeouts, per drone slot
  bool started_once_ = false;
  bool running_ = false;
  bool closed_ = false;
  bool advancing_ = false;
  uint64_t episode_ = 0;
  uint64_t episodes_finished_ = 0;

  std::vector<NodeId> pending_;  // requested targets this step
  std::vector<bool> acted_;      // an action arrived this step
  std::vector<bool> required_;   // a controlled, active drone we wait for
  wire::TranscriptHash transcript_;
};

}  // namespace skylane::server
