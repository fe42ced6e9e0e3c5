// One row of a learning curve (one training episode) and its CSV form.
#pragma once

#include <cstdint>
#include <string>

namespace skylane {

// One row of the learning curve.
struct EpisodeRecord {
  int64_t episode = 0;  // 0-based over the whole run
  int round = 1;
  int drones = 0;
  int arrived = 0;
  int team_cost = 0;
  bool collision = false;
  bool truncated = false;
  int steps = 0;
  double epsilon = 0.0;
  double loss = 0.0;  // mean TD loss of the updates in this episode (0 when none)
};
std::string EpisodeCsvHeader();
std::string EpisodeCsvRow(const EpisodeRecord& r);
}  // namespace skylane
