// The learner's progress lines: goal rate and team cost over the last episodes, speed and ETA.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "common/train/episode_record.h"

namespace skylane::learner {

// "1h2m3s" (or "?" for a negative or absurd value).
std::string FormatDuration(double seconds);

// Logs one line every two seconds (and at the last episode) about the episodes since the last.
class ProgressLog {
 public:
  ProgressLog(std::string method, int rounds, int64_t start_episode, int64_t total_episodes);
  void Add(const EpisodeRecord& r);
  double elapsed_s() const;

 private:
  std::string method_;
  int rounds_;
  int64_t start_episode_;
  int64_t total_;
  std::chrono::steady_clock::time_point t0_;
  std::chrono::steady_clock::time_point last_print_;
  int window_n_ = 0, window_arrived_ = 0, window_drones_ = 0, window_cost_n_ = 0;
  double window_cost_ = 0;
};

}  // namespace skylane::learner
