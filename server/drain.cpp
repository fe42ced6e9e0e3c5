#include "server/drain.h"

#include <spdlog/spdlog.h>

#include "server/room.h"
#include "server/server.h"

namespace skylane::server {

namespace asio = boost::asio;

Drain::Drain(const Strand& lobby, Server& server)
    : lobby_(lobby), server_(server), deadline_(lobby) {}

Drain::~Drain() { *alive_ = false; }

void Drain::Start(const std::string& reason, std::chrono::milliseconds limit) {
  if (active_ || cancelled_) return;
  reason_ = reason;
  active_ = true;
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

// On the room's strand.
void Drain::OnRoomEpisodeEnd(const Room& room, uint64_t, bool aborted) {
  if (!active_ || cancelled_) return;
  if (!aborted) ++finished_;
  // Posted to the room's own strand after the room's handling: the lockstep's next-episode start
  // is posted there after this, so the room is closed before it runs (and it starts nothing).
  server_.CloseRoomForDrain(room, reason_);
}

void Drain::CloseIdleRooms() {
  for (const Room* r : server_.Rooms()) {
    if (!r->closed()) server_.CloseRoomForDrain(*r, reason_);
  }
  server_.ShutdownIfDrained(reason_);  // nothing open: at once (else when the last one closes)
}

}  // namespace skylane::server
