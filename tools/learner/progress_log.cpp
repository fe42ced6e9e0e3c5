#include "progress_log.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <sstream>

namespace skylane::learner {

std::string FormatDuration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  const int t = static_cast<int>(s + 0.5);
  std::ostringstream o;
  if (t >= 3600) o << t / 3600 << "h";
  if (t >= 60) o << (t / 60) % 60 << "m";
  o << t % 60 << "s";
  return o.str();
}

ProgressLog::ProgressLog(std::string method, int rounds, int64_t start_episode,
                         int64_t total_episodes)
    : method_(std::move(method)),
      rounds_(rounds),
      start_episode_(start_episode),
      total_(total_episodes),
      t0_(std::chrono::steady_clock::now()),
      last_print_(t0_) {}

double ProgressLog::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void ProgressLog::Add(const EpisodeRecord& r) {
  ++window_n_;
  window_arrived_ += r.arrived;
  window_drones_ += r.drones;
  if (r.arrived == r.drones) window_cost_ += r.team_cost, ++window_cost_n_;
  const auto now = std::chrono::steady_clock::now();
  const bool last = r.episode + 1 == total_;
  if (std::chrono::duration<double>(now - last_print_).count() < 2.0 && !last) return;
  const double el = std::chrono::duration<double>(now - t0_).count();
  const double done = static_cast<double>(r.episode + 1 - start_episode_);
  const double eta = el / std::max(1.0, done) * (total_ - r.episode - 1);
  spdlog::info(
      "{} round {}/{} episode {}/{} goal {:.3f} cost {:.1f} eps {:.3f} loss {:.4f} "
      "{:.0f} ep/s ETA {}",
      method_, r.round, rounds_, r.episode + 1, total_,
      window_drones_ ? double(window_arrived_) / window_drones_ : 0.0,
      window_cost_n_ ? window_cost_ / window_cost_n_ : 0.0, r.epsilon, r.loss,
      done / std::max(el, 1e-9), FormatDuration(eta));
  window_n_ = window_arrived_ = window_drones_ = window_cost_n_ = 0;
  window_cost_ = 0;
  last_print_ = now;
}

}  // namespace skylane::learner
