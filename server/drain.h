// The graceful drain (SIGTERM): no new rooms, joins or episodes; each room closes once its
// running episode ends (its members get RoomClosed and a Goodbye), and the server shuts down when
// no room is left open, or at the deadline (the episodes still running are then cut).
#pragma once

#include <boost/asio.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/room_observer.h"

namespace skylane::server {

class Server;

class Drain : public RoomObserver {
 public:
  Drain(boost::asio::io_context& io, Server& server);
  ~Drain() override;

  // Starts draining (once): rooms with no episode running close at once, the others when their
  // episode ends. A `limit` of 0 shuts the server down at once.
  void Start(const std::string& reason, std::chrono::milliseconds limit);
  bool active() const { return active_; }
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
  // Closes every open room with no episode running; shuts the server down when none is left.
  void CloseIdleRooms();

  boost::asio::io_context& io_;
  Server& server_;
  boost::asio::steady_timer deadline_;
  std::string reason_;
  bool active_ = false;
  bool cancelled_ = false;
  uint64_t finished_ = 0;
  uint64_t cut_ = 0;
  std::chrono::steady_clock::time_point started_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace skylane::server
