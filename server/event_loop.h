// The server's event loop: io_context::run, or busy polling for a while after each event.
#pragma once

#include <boost/asio.hpp>
#include <chrono>

namespace skylane::server {

// Runs `io` until it stops or runs out of work. With `busy_poll` > 0 the loop keeps polling
// (without sleeping) for that long after the last handler ran before it blocks again: a lockstep
// step then finds the server awake, which saves the wake-up of an idle CPU (several µs on a VM)
// at the price of a busy core while a room steps. An idle server still sleeps.
void RunEventLoop(boost::asio::io_context& io, std::chrono::microseconds busy_poll);

}  // namespace skylane::server
