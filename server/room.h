// A room: the Asio adapter of one Lockstep — its members, step timer and broadcasts.
#pragma once

#include <boost/asio.hpp>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/maps/map.h"
#include "proto/messages.h"
#include "proto/swarm.h"
#include "proto/wire.h"
#include "server/lockstep.h"
#include "server/participant.h"
#include "server/room_observer.h"
#include "server/server_config.h"

namespace skylane::server {

class Room : public LockstepListener {
 public:
  struct Options {
    uint32_t evict_after_timeouts = 0;  // consecutive step timeouts that release a client's drones
    uint64_t max_policy_bytes = 4u << 20;  // a larger policy update is refused
    ParticipantId creator = kNobody;       // a client's room: it owns it
  };
  // `spec.max_steps` and `spec.step_timeout_ms` must already be resolved (non-zero).
  Room(boost::asio::io_context& io, RoomSpec spec, Map map, Options options);
  Room(boost::asio::io_context& io, RoomSpec spec, Map map) : Room(io, spec, map, Options{}) {}
  ~Room() override;

  const std::string& name() const { return lockstep_.spec().name; }
  const RoomSpec& spec() const { return lockstep_.spec(); }
  bool closed() const { return lockstep_.closed(); }
  bool running() const { return lockstep_.running(); }
  wire::RoomInfo Info() const;
  const wire::MapInfo& map_message() const { return map_message_; }
  ParticipantId creator() const { return options_.creator; }
  std::size_t num_members() const { return members_.size(); }
  bool HasMember(ParticipantId id) const;

  void Join(const std::shared_ptr<Participant>& member);
  // Releases the member's drones; its drones wait from now on (UNCONTROLLED events).
  void Leave(Participant& member, const std::string& reason);
  void Claim(Participant& member, const wire::ClaimDrones& claim);
  void Release(Participant& member, const wire::ReleaseDrones& release);
  // SwarmResync (minor 4): a full frame now while the member's drones must act, else next step.
  void Resync(Participant& member);
  // Members in a swarm mode (minor 4), for tests and metrics.
  std::size_t num_swarm_members() const { return swarm_.size(); }
  void OnAction(Participant& member, const wire::Action& action);
  void RelayPolicyUpdate(Participant& from, const wire::PolicyUpdate& update);
  void RelayPolicyReport(Participant& from, const wire::PolicyReport& report);
  // Tells every member, releases all drones and stops stepping.
  void Close(const std::string& reason);

  uint64_t episodes_finished() const { return lockstep_.episodes_finished(); }
  // When an episode last started, stepped or ended (or the room was made): members that only
  // listen are not idle while it moves.
  std::chrono::steady_clock::time_point last_activity() const { return last_activity_; }

  // Observer hook (the HTTP viewer stream, the recorder): called after each episode start, step,
  // episode end and on closing. The observer must outlive the room or be removed first.
  void AddObserver(RoomObserver* observer);
  void RemoveObserver(RoomObserver* observer);
  const Map& map() const { return map_; }
  const World& world() const { return lockstep_.world(); }
  uint64_t episode() const { return lockstep_.episode(); }

 private:
  // LockstepListener
  void OnEpisodeStart(uint64_t episode, const Task& task) override;
  void OnObservationDue(DroneId drone, ParticipantId owner) override;
  void OnStepReady(ParticipantId only) override;
  void OnStepTimeout(DroneId drone, ParticipantId owner) override;
  void OnEvicted(ParticipantId owner, const std::vector<DroneId>& drones, int timeouts) override;
  void OnStepResult(const StepResult& result, const std::vector<wire::Event>& server_events,
                    const std::vector<NodeId>& applied) override;
  void OnEpisodeEnd(uint64_t episode, bool aborted, uint64_t transcript_hash) override;
  void OnDeadlineSet() override;
  void ScheduleIdleStep(uint64_t episode, int step) override;
  void ScheduleNextEpisode() override;
  void OnFinished(uint64_t episodes) override;

  Participant* Member(ParticipantId id) const;
  // Serializes once and queues the same frame for every member (optionally but one).
  void Broadcast(const wire::Envelope& message, const Participant* except = nullptr);
  void SendClaimed(Participant& member, const std::vector<DroneId>& drones);
  // The step timer is armed lazily: a new step only moves the lockstep's deadline, and the timer,
  // when it fires early, re-arms itself for the current deadline (no timer syscalls per step).
  void ArmStepTimer();
  // The acting list of a swarm member: `due` drones, ascending, with their legal actions.
  std::vector<wire::DroneActions> Acting(std::vector<DroneId>& due) const;

  // A member in a swarm mode: its stream's cursor and its drones due this step.
  struct SwarmMember {
    wire::SwarmCursor cursor;
    std::vector<DroneId> due;
  };

  boost::asio::io_context& io_;
  Options options_;
  Map map_;
  wire::MapInfo map_message_;
  Lockstep lockstep_;
  boost::asio::steady_timer step_timer_;
  bool timer_armed_ = false;
  std::shared_ptr<bool> alive_;
  std::vector<std::shared_ptr<Participant>> members_;
  std::vector<RoomObserver*> observers_;
  std::map<ParticipantId, SwarmMember> swarm_;  // at most one per member
  wire::SwarmFrames frames_;
  std::chrono::steady_clock::time_point last_activity_ = std::chrono::steady_clock::now();
};

}  // namespace skylane::server
