#include "server/episode_log.h"

#include <spdlog/spdlog.h>

#include <utility>

namespace skylane::server {

EpisodeLog::EpisodeLog(std::string room, std::function<Clock::time_point()> clock)
    : room_(std::move(room)), clock_(std::move(clock)) {}

void EpisodeLog::Write(const std::string& line) {
  spdlog::info("room {}: {}", room_, line);
  ++lines_;
  last_line_ = clock_();
}

void EpisodeLog::Add(const Episode& e) {
  const auto now = clock_();
  if (alone_ < kFirstAlone || (count_ == 0 && now - last_line_ >= kPeriod)) {
    ++alone_;
    Write(fmt::format("episode {} {}: {} steps, {}/{} arrived, team cost {}, {} collision(s){}",
                      e.index, e.aborted ? "aborted" : (e.terminated ? "terminated" : "truncated"),
                      e.steps, e.arrived, e.drones, e.team_cost, e.collisions,
                      e.truncated ? " (max steps)" : ""));
    return;
  }
  if (count_ == 0) {
    first_ = e.index;
    since_ = last_line_;
  }
  last_ = e.index;
  ++count_;
  aborted_ += e.aborted;
  terminated_ += !e.aborted && e.terminated;
  truncated_ += !e.aborted && !e.terminated;
  steps_ += static_cast<uint64_t>(e.steps);
  arrived_ += static_cast<uint64_t>(e.arrived);
  drones_ += static_cast<uint64_t>(e.drones);
  team_cost_ += e.team_cost;
  collisions_ += static_cast<uint64_t>(e.collisions);
  if (now - last_line_ >= kPeriod) Flush();
}

void EpisodeLog::Flush() {
  if (count_ == 0) return;
  const double seconds = std::chrono::duration<double>(clock_() - since_).count();
  const double n = static_cast<double>(count_);
  Write(fmt::format(
      "episodes {}-{}: {} in {:.1f} s ({:.0f}/s): {} terminated, {} truncated, {} aborted; "
      "mean {:.1f} steps, {:.1f}% arrived, mean team cost {:.1f}, {} collision(s)",
      first_, last_, count_, seconds, seconds > 0 ? n / seconds : 0.0, terminated_, truncated_,
      aborted_, static_cast<double>(steps_) / n,
      drones_ > 0 ? 100.0 * static_cast<double>(arrived_) / static_cast<double>(drones_) : 0.0,
      static_cast<double>(team_cost_) / n, collisions_));
  count_ = terminated_ = truncated_ = aborted_ = steps_ = arrived_ = drones_ = collisions_ = 0;
  team_cost_ = 0;
}

}  // namespace skylane::server
