// What the connections did, counted for /metrics: frames and bytes each way, errors sent by wire
// code, slow consumers dropped. Relaxed atomics: every session updates them from the thread of
// the strand (lobby or room) that owns it at the time, /metrics reads them from the lobby.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace skylane::server {

struct WireCounters {
  // A counter any thread may add to; reading it gives its value (relaxed: for /metrics only).
  class Count {
   public:
    Count& operator+=(uint64_t n) {
      value_.fetch_add(n, std::memory_order_relaxed);
      return *this;
    }
    Count& operator++() { return *this += 1; }
    operator uint64_t() const { return value_.load(std::memory_order_relaxed); }

   private:
    std::atomic<uint64_t> value_{0};
  };

  static constexpr int kMaxErrorCode = 63;  // wire error codes above it count as this one
  Count frames_received;
  Count frames_sent;
  Count bytes_received;
  Count bytes_sent;
  Count slow_consumer_drops;
  Count connections_accepted;
  std::array<Count, kMaxErrorCode + 1> errors{};  // by wire::ErrorCode

  void CountError(int code) { ++errors[code < 0 || code > kMaxErrorCode ? kMaxErrorCode : code]; }
};

}  // namespace skylane::server
