#include "server/event_loop.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <string>
#include <thread>
#include <vector>

namespace skylane::server {

namespace {

// The loop proper; a handler's exception leaves it (and is caught by RunEventLoop).
void RunUntilStopped(boost::asio::io_context& io, std::chrono::microseconds busy_poll) {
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

}  // namespace

void LogHandlerFailure(const std::string& where, const std::string& what) {
  static std::atomic<uint64_t> count{0};
  const uint64_t n = ++count;
  if (n > 10 && n % 1000 != 0) return;
  spdlog::error("{}: a handler failed: {}{}", where, what,
                n > 10 ? " (" + std::to_string(n) + " failures so far)" : "");
}

uint64_t RunEventLoop(boost::asio::io_context& io, std::chrono::microseconds busy_poll) {
  uint64_t escaped = 0;
  for (;;) {
    try {
      RunUntilStopped(io, busy_poll);
      return escaped;
    } catch (const std::exception& e) {
      ++escaped;
      LogHandlerFailure("event loop", e.what());
    } catch (...) {
      ++escaped;
      LogHandlerFailure("event loop", "unknown exception");
    }
  }
}

IoPool::IoPool(unsigned threads) {
  for (unsigned i = 0; i < std::max(1u, threads); ++i) {
    contexts_.push_back(std::make_unique<boost::asio::io_context>(1));  // one thread runs each
  }
}

std::vector<boost::asio::io_context*> IoPool::contexts() const {
  std::vector<boost::asio::io_context*> out;
  for (const auto& c : contexts_) out.push_back(c.get());
  return out;
}

uint64_t IoPool::Run(std::chrono::microseconds busy_poll) {
  std::atomic<uint64_t> escaped{0};
  std::vector<std::thread> threads;
  for (std::size_t i = 1; i < contexts_.size(); ++i) {
    threads.emplace_back(
        [this, i, &escaped, busy_poll] { escaped += RunEventLoop(*contexts_[i], busy_poll); });
  }
  escaped += RunEventLoop(*contexts_[0], busy_poll);
  for (auto& t : threads) t.join();
  return escaped.load();
}

void IoPool::Stop() {
  for (auto& c : contexts_) c->stop();
}

unsigned IoThreads(uint32_t requested) {
  if (requested > 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace skylane::server
