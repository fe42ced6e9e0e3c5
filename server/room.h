// A room: one World, its members and drone claims, and the lockstep that advances it.
#pragma once

#include <boost/asio.hpp>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/core/world.h"
#include "common/maps/map.h"
#include "proto/wire.h"
#include "server/server_config.h"
#include "server/session.h"

namespace skylane::server {

class Room {
 public:
  // `spec.max_steps` and `spec.step_timeout_ms` must already be resolved (non-zero).
  Room(boost::asio::io_context& io, RoomSpec spec, Map map);
  ~Room();

  const std::string& name() const { return spec_.name; }
  const RoomSpec& spec() const { return spec_; }
  bool closed() const { return closed_; }
  wire::RoomInfo Info() const;
  const wire::MapInfo& map_message() const { return map_message_; }

  void Join(const std::shared_ptr<Session>& session);
  // Releases the session's drones; its drones wait from now on (UNCONTROLLED events).
  void Leave(Session& session, const std::string& reason);
  void Claim(Session& session, const wire::ClaimDrones& claim);
  void Release(Session& session, const wire::ReleaseDrones& release);
  void OnAction(Session& session, const wire::Action& action);
  void RelayPolicyUpdate(Session& from, const wire::PolicyUpdate& update);
  void RelayPolicyReport(Session& from, const wire::PolicyReport& report);
  // Tells every member, releases all drones and stops stepping.
  void Close(const std::string& reason);

  uint64_t episodes_finished() const { return episodes_finished_; }

 private:
  std::vector<DroneId> DronesOf(const Session& session) const;
  int NumClaimed() const;
  void Broadcast(const wire::Envelope& message);
  void SendClaimed(Session& session);
  void MaybeStartEpisode();
  void StartEpisode();
  void BeginStep();
  void SendObservation(DroneId drone);
  void CheckAllActed();
  // The step timer is armed lazily: BeginStep only moves step_deadline_, and the timer, when it
  // fires early, re-arms itself for the current deadline (no timer syscalls on a normal step).
  void ArmStepTimer();
  void OnStepTimer();
  void Advance(bool timed_out);
  void EndEpisode(bool aborted);
  void ScheduleNextEpisode();

  boost::asio::io_context& io_;
  RoomSpec spec_;
  Map map_;
  wire::MapInfo map_message_;
  World world_;
  boost::asio::steady_timer step_timer_;
  std::chrono::steady_clock::time_point step_deadline_ =
      std::chrono::steady_clock::time_point::max();
  bool timer_armed_ = false;
  std::shared_ptr<bool> alive_;

  std::vector<std::shared_ptr<Session>> members_;
  std::vector<Session*> owner_;  // per drone slot; nullptr = unclaimed
  bool started_once_ = false;
  bool running_ = false;
  bool closed_ = false;
  bool advancing_ = false;
  uint64_t episode_ = 0;  // current (or next) episode index
  uint64_t episodes_finished_ = 0;

  // Current step bookkeeping.
  std::vector<NodeId> pending_;  // chosen targets
  std::vector<bool> acted_;      // an action arrived this step
  std::vector<bool> required_;   // a controlled, active drone we wait for
  std::vector<bool> observed_;   // its controller was sent this step's observation
  std::vector<std::string> server_errors_;
  wire::TranscriptHash transcript_;
  int episode_collisions_ = 0;
};

}  // namespace skylane::server
