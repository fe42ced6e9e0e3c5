// The server's Prometheus metrics: what the rooms did (steps, episodes, step latency), watched as
// a room observer, and the text exposition format of everything /metrics shows. Rooms call it
// from their own strands (threads) and /metrics reads it from the lobby: its room counts sit
// behind one mutex, the wire counters are atomics.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "server/room_observer.h"
#include "server/wire_counters.h"

namespace skylane::server {

class Server;

class ServerMetrics : public RoomObserver {
 public:
  // Upper bounds of the step latency histogram's buckets, seconds (then +Inf).
  static constexpr std::array<double, 15> kStepBuckets = {0.0001, 0.00025, 0.0005, 0.001, 0.0025,
                                                          0.005,  0.01,    0.025,  0.05,  0.1,
                                                          0.25,   0.5,     1.0,    2.5,   5.0};

  WireCounters& wire() { return wire_; }
  const WireCounters& wire() const { return wire_; }
  void CountMapLoadFailure() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++map_load_failures_;
  }
  // A room is gone (removed by the server): its series go with it.
  void Forget(const Room& room) {
    std::lock_guard<std::mutex> lock(mutex_);
    rooms_.erase(&room);
  }

  uint64_t steps(const Room& room) const;
  uint64_t episodes_aborted() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return episodes_aborted_;
  }

  // The text exposition format (version 0.0.4) of every metric. Its size is bounded: one line
  // per room per series (rooms are bounded by max_rooms) and one per wire error code.
  std::string Text(const Server& server) const;

  // RoomObserver
  void OnRoomEpisodeStart(const Room& room, uint64_t episode, const Task& task) override;
  void OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                  const StepResult& result) override;
  void OnRoomEpisodeEnd(const Room& room, uint64_t episode, bool aborted) override;
  void OnRoomClosed(const Room& room, const std::string& reason) override;

 private:
  using Clock = std::chrono::steady_clock;
  struct RoomCounts {
    uint64_t steps = 0;
    uint64_t episodes = 0;
    Clock::time_point last = Clock::now();  // the episode start or the last step
  };

  WireCounters wire_;
  mutable std::mutex mutex_;  // guards what follows
  std::map<const Room*, RoomCounts> rooms_;
  std::array<uint64_t, kStepBuckets.size() + 1> step_buckets_{};  // not cumulative; last = +Inf
  double step_seconds_sum_ = 0;
  uint64_t step_count_ = 0;
  uint64_t episodes_aborted_ = 0;
  uint64_t map_load_failures_ = 0;
};

}  // namespace skylane::server
