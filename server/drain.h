// The graceful drain (SIGTERM): no new rooms, joins or episodes; each room closes once its
// running episode ends (its members get RoomClosed and a Goodbye), and the server shuts down when
// no room is left open, or at the deadline (the episodes still running are then cut). It runs on
// the lobby strand; rooms tell it of their episode ends from their own strands.
#pragma once

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/room_observer.h"
#include "server/strand.h"

namespace skylane::server {

class Server;

class Drain : public RoomObserver {
 public:
  Drain(const Strand& lobby, Server& server);
  ~Drain() override;

  // Starts draining (once): rooms with no episode running close at once, the others when their
  // episode ends. A `limit` of 0 shuts the server down at once.
  void Start(const std::string& reason, std::chrono::milliseconds limit);
  bool active() const { return active_; }  // any thread
  // The server shuts down: no more drain work (the timer stops).
  void Cancel();
  // Episodes that ended by themselves while draining, and episodes cut by the shutdown that
  // ended the drain (at the deadline, on a second signal, or at once with no limit).
  uint64_t episodes_finished() const { return finished_; }
  uint64_t episodes_cut() const { return cut_; }

  // RoomObserver
  void OnRoomEpisodeStart(const Room&, uint64_t, const Task&) override {}
  void OnRoomStep(const Room&, const std::vector<NodeId>&, const StepResult&) override {}
  void OnRoomEpisodeEnd(const Room& room, uint64_t episode, bool aborted) override;
  void OnRoomClosed(const Room&, const std::string&) override {}

 private:
  // Closes every open room with no episode running (on its strand); the server shuts down once
  // none is left open.
  void CloseIdleRooms();

  Strand lobby_;
  Server& server_;
  boost::asio::steady_timer deadline_;
  std::string reason_;  // set before active_ (read by rooms once they see it active)
  std::atomic<bool> active_{false};
  std::atomic<bool> cancelled_{false};
  std::atomic<uint64_t> finished_{0};
  std::atomic<uint64_t> cut_{0};
  std::chrono::steady_clock::time_point started_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace skylane::server
