// The server's event loop: io_context::run, or busy polling for a while after each event.
#pragma once

#include <boost/asio.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace skylane::server {

// Runs `io` until it stops or runs out of work. With `busy_poll` > 0 the loop keeps polling
// (without sleeping) for that long after the last handler ran before it blocks again: a lockstep
// step then finds the server awake, which saves the wake-up of an idle CPU (several µs on a VM)
// at the price of a busy core while a room steps. An idle server still sleeps.
// Last resort: an exception that escapes a handler is logged (rate-limited) and the loop goes
// on, so one bad request never stops the server (handlers catch their own failures first and
// close just their connection). Returns how many exceptions escaped.
uint64_t RunEventLoop(boost::asio::io_context& io, std::chrono::microseconds busy_poll);

// The server's I/O threads: one io_context per thread (each runs like the single loop: no handler
// ever waits for, or wakes, another thread on its own). The first is the lobby's; the server
// places its rooms on all of them in turn, and a session's socket follows it to its room's.
class IoPool {
 public:
  explicit IoPool(unsigned threads);
  boost::asio::io_context& main() { return *contexts_.front(); }
  std::vector<boost::asio::io_context*> contexts() const;
  // Runs each context on a thread of its own (the first on the calling thread) until every one
  // has stopped or run out of work. Returns the exceptions that escaped.
  uint64_t Run(std::chrono::microseconds busy_poll);
  void Stop();  // stops every context

 private:
  std::vector<std::unique_ptr<boost::asio::io_context>> contexts_;
};

// The I/O threads for a requested count: 0 means the core count (at least 1).
unsigned IoThreads(uint32_t requested);

// Logs a handler's failure: the first 10, then every 1000th (a hostile client could fill the log).
void LogHandlerFailure(const std::string& where, const std::string& what);

}  // namespace skylane::server
