// The server's event loop: io_context::run, or busy polling for a while after each event.
#pragma once

#include <boost/asio.hpp>
#include <chrono>
#include <cstdint>
#include <string>

namespace skylane::server {

// Runs `io` until it stops or runs out of work. With `busy_poll` > 0 the loop keeps polling
// (without sleeping) for that long after the last handler ran before it blocks again: a lockstep
// step then finds the server awake, which saves the wake-up of an idle CPU (several µs on a VM)
// at the price of a busy core while a room steps. An idle server still sleeps.
// Last resort: an exception that escapes a handler is logged (rate-limited) and the loop goes
// on, so one bad request never stops the server (handlers catch their own failures first and
// close just their connection). Returns how many exceptions escaped.
uint64_t RunEventLoop(boost::asio::io_context& io, std::chrono::microseconds busy_poll);
// The same on `threads` threads (this one and threads - 1 more; each busy-polls when asked),
// which rooms share: each room runs on its own strand. Returns the exceptions that escaped.
uint64_t RunEventLoop(boost::asio::io_context& io, std::chrono::microseconds busy_poll,
                      unsigned threads);

// The I/O threads for a requested count: 0 means the core count (at least 1).
unsigned IoThreads(uint32_t requested);

// Logs a handler's failure: the first 10, then every 1000th (a hostile client could fill the log).
void LogHandlerFailure(const std::string& where, const std::string& what);

}  // namespace skylane::server
