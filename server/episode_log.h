// A room's episode log: its first episodes one line each, then one summary line per period (and
// at close), so a room ending thousands of episodes per second writes a line every few seconds.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

namespace skylane::server {

class EpisodeLog {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::seconds kPeriod{5};
  static constexpr uint64_t kFirstAlone = 10;  // a room's first episodes get a line each

  struct Episode {
    uint64_t index = 0;
    bool aborted = false;
    bool terminated = false;
    bool truncated = false;
    int steps = 0;
    int arrived = 0;
    int drones = 0;
    int team_cost = 0;
    int collisions = 0;
  };

  EpisodeLog(std::string room, std::function<Clock::time_point()> clock);
  // Logs the episode alone when it is one of the room's first kFirstAlone, or when the last line
  // is a period old and nothing is pending; otherwise adds it to the summary, which is written
  // once a period has passed since the last line.
  void Add(const Episode& e);
  // Writes the pending summary, if any (the room closes).
  void Flush();
  uint64_t lines() const { return lines_; }

 private:
  void Write(const std::string& line);

  std::string room_;
  std::function<Clock::time_point()> clock_;
  Clock::time_point last_line_{};
  uint64_t alone_ = 0;  // episodes logged alone
  uint64_t lines_ = 0;
  // The pending summary.
  uint64_t first_ = 0, last_ = 0, count_ = 0, terminated_ = 0, truncated_ = 0, aborted_ = 0;
  uint64_t steps_ = 0, arrived_ = 0, drones_ = 0, collisions_ = 0;
  int64_t team_cost_ = 0;
  Clock::time_point since_{};
};

}  // namespace skylane::server
