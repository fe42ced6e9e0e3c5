#include "server/drain.h"

#include <spdlog/spdlog.h>

#include "server/room.h"
#include "server/server.h"

namespace skylane::server {

namespace asio = boost::asio;

Drain::Drain(asio::io_context& io, Server& server) : io_(io), server_(server), deadline_(io) {}

Drain::~Drain() { *alive_ = false; }

void Drain::Start(const std::string& reason, std::chrono::milliseconds limit) {
  if (active_ || cancelled_) return;
  active_ = true;
  reason_ = reason;
  started_ = std::chrono::steady_clock::now();
  int running = 0;
  for (const Room* r : server_.Rooms()) running += r->running();
  spdlog::info(
      "draining ({}): not ready, no new rooms, joins or episodes; {} episode(s) running, "
      "waiting up to {} ms for them",
      reason, running, limit.count());
  if (limit.count() <= 0) {
    server_.Shutdown(reason_);
    return;
  }
  deadline_.expires_after(limit);
  std::weak_ptr<bool> alive = alive_;
  deadline_.async_wait([this, alive, limit](const boost::system::error_code& ec) {
    if (ec || alive.expired() || cancelled_) return;
    int running = 0;
    for (const Room* r : server_.Rooms()) running += r->running();
    spdlog::warn("drain: {} ms passed; cutting the {} episode(s) still running", limit.count(),
                 running);
    server_.Shutdown(reason_);
  });
  CloseIdleRooms();
}

void Drain::Cancel() {
  if (cancelled_) return;
  cancelled_ = true;
  deadline_.cancel();
  if (active_) {
    // The shutdown that follows aborts what still runs (the deadline, a second signal, no limit).
    for (const Room* r : server_.Rooms()) cut_ += r->running();
    spdlog::info("drain ({}): {} episode(s) finished, {} cut, in {} ms", reason_, finished_, cut_,
                 std::chrono::duration_cast<std::chrono::milliseconds>(
                     std::chrono::steady_clock::now() - started_)
                     .count());
  }
}

void Drain::OnRoomEpisodeEnd(const Room&, uint64_t, bool aborted) {
  if (!active_ || cancelled_) return;
  if (!aborted) ++finished_;
  // After the room's own handling: the lockstep's next-episode start is posted after this, so
  // the room is closed before it runs (and it then starts nothing).
  std::weak_ptr<bool> alive = alive_;
  asio::post(io_, [this, alive] {
    if (!alive.expired() && !cancelled_) CloseIdleRooms();
  });
}

void Drain::CloseIdleRooms() {
  bool open = false;
  for (const Room* r : server_.Rooms()) {
    if (r->closed()) continue;
    if (r->running()) {
      open = true;
      continue;
    }
    if (Room* room = server_.FindRoom(r->name())) server_.CloseRoomForDrain(*room, reason_);
  }
  if (!open) server_.Shutdown(reason_);
}

}  // namespace skylane::server
