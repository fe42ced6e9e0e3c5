// What the connections did, counted for /metrics: frames and bytes each way, errors sent by wire
// code, slow consumers dropped. Plain integers: only the event loop's thread touches them.
#pragma once

#include <array>
#include <cstdint>

namespace skylane::server {

struct WireCounters {
  static constexpr int kMaxErrorCode = 63;  // wire error codes above it count as this one
  uint64_t frames_received = 0;
  uint64_t frames_sent = 0;
  uint64_t bytes_received = 0;
  uint64_t bytes_sent = 0;
  uint64_t slow_consumer_drops = 0;
  uint64_t connections_accepted = 0;
  std::array<uint64_t, kMaxErrorCode + 1> errors{};  // by wire::ErrorCode

  void CountError(int code) { ++errors[code < 0 || code > kMaxErrorCode ? kMaxErrorCode : code]; }
};

}  // namespace skylane::server
