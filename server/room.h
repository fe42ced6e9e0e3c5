// A room: the Asio adapter of one Lockstep — its members, step timer and broadcasts. It runs on a
// strand of its own: its lockstep, members and timer are touched only there (Run posts there);
// what the lobby and other threads read (running, closed, members, episode, step, Info) is
// published in atomics and a mutex-guarded copy of the claims.
#pragma once

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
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
#include "server/strand.h"

namespace skylane::server {

class Room : public LockstepListener, public std::enable_shared_from_this<Room> {
 public:
  struct Options {
    uint32_t evict_after_timeouts = 0;  // consecutive step timeouts that release a client's drones
    uint64_t max_policy_bytes = 4u << 20;  // a larger policy update is refused
    ParticipantId creator = kNobody;       // a client's room: it owns it
  };
  // `spec.max_steps` and `spec.step_timeout_ms` must already be resolved (non-zero). A room is
  // owned by a shared_ptr (its handlers hold weak references to it).
  Room(boost::asio::io_context& io, RoomSpec spec, Map map, Options options);
  ~Room() override;

  const std::string& name() const { return lockstep_.spec().name; }
  const RoomSpec& spec() const { return lockstep_.spec(); }
  // Any thread: the published state (on the room's strand, always the lockstep's own).
  bool closed() const { return closed_.load(); }
  bool running() const { return running_.load(); }
  wire::RoomInfo Info() const;
  std::size_t num_members() const { return num_members_.load(); }
  // The current (or next) episode and its step, for GET /rooms.
  uint64_t episode_published() const { return episode_.load(); }
  int step_published() const { return step_.load(); }
  // When an episode last started, stepped or ended (or the room was made): members that only
  // listen are not idle while it moves.
  std::chrono::steady_clock::time_point last_activity() const {
    return std::chrono::steady_clock::time_point(
        std::chrono::steady_clock::duration(last_activity_.load()));
  }
  const wire::MapInfo& map_message() const { return map_message_; }
  ParticipantId creator() const { return options_.creator; }
  // The strand the room runs on; Run(f) posts f there, holding the room alive while it runs.
  const Strand& strand() const { return strand_; }
  // Const too: observers, which see a const room, may ask it to run something on its strand.
  template <class F>
  void Run(F f) const {
    boost::asio::post(strand_, [weak = weak_from_this(), f = std::move(f)]() mutable {
      if (const auto self = weak.lock()) f(const_cast<Room&>(*self));
    });
  }

  // The rest: on the room's strand only.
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
  // Sends every member a Goodbye with `reason` and disconnects it (`why` goes to the log).
  void SayGoodbye(const std::string& reason, const std::string& why);

  uint64_t episodes_finished() const { return lockstep_.episodes_finished(); }

  // Observer hook (the HTTP viewer stream, the recorder): called after each episode start, step,
  // episode end and on closing, on the room's strand. Any thread may add or remove one: the
  // calls hold a mutex that RemoveObserver takes, so once it returns no call is running. The
  // observer must outlive the room or be removed first.
  void AddObserver(RoomObserver* observer);
  void RemoveObserver(RoomObserver* observer);
  const Map& map() const { return map_; }
  // The world as the room was made (its rules and settings; any thread: it never changes), for
  // replay headers.
  const World& configured_world() const { return configured_world_; }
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
  // Publishes the state other threads read; `claims` also the claimed drones (for Info).
  void Publish(bool claims);
  void Touch();  // last_activity_ = now

  // A member in a swarm mode: its stream's cursor and its drones due this step.
  struct SwarmMember {
    wire::SwarmCursor cursor;
    std::vector<DroneId> due;
  };

  Strand strand_;
  Options options_;
  Map map_;
  wire::MapInfo map_message_;
  Lockstep lockstep_;
  const World configured_world_;
  boost::asio::steady_timer step_timer_;
  bool timer_armed_ = false;
  std::vector<std::shared_ptr<Participant>> members_;
  // Observers: added and removed from any thread, called on the strand with the mutex held
  // (recursive: an observer may remove itself from OnRoomClosed).
  mutable std::recursive_mutex observers_mutex_;
  std::vector<RoomObserver*> observers_;
  std::map<ParticipantId, SwarmMember> swarm_;  // at most one per member
  wire::SwarmFrames frames_;

  // Published for other threads.
  std::atomic<bool> running_{false};
  std::atomic<bool> closed_{false};
  std::atomic<std::size_t> num_members_{0};
  std::atomic<uint64_t> episode_{0};
  std::atomic<int> step_{0};
  std::atomic<std::chrono::steady_clock::rep> last_activity_{
      std::chrono::steady_clock::now().time_since_epoch().count()};
  mutable std::mutex claims_mutex_;
  std::vector<bool> claims_;  // lockstep_.claimed() as last published
};

}  // namespace skylane::server
