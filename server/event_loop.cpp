#include "server/event_loop.h"

namespace skylane::server {

void RunEventLoop(boost::asio::io_context& io, std::chrono::microseconds busy_poll) {
  if (busy_poll.count() <= 0) {
    io.run();
    return;
  }
  using Clock = std::chrono::steady_clock;
  while (!io.stopped()) {
    if (io.run_one() == 0) break;  // blocks for the next event; 0 = stopped or out of work
    auto last = Clock::now();
    while (!io.stopped()) {
      if (io.poll() > 0) {
        last = Clock::now();
      } else if (Clock::now() - last >= busy_poll) {
        break;
      }
    }
  }
}

}  // namespace skylane::server
