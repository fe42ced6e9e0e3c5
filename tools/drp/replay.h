// Replaying recorded DRP episodes through the C++ DRP rules and comparing every recorded field.
#pragma once

#include <string>
#include <vector>

namespace skylane::drp {

struct ReplayReport {
  int episodes = 0;
  int identical = 0;
  int steps = 0;
  // Empty when every episode is identical; otherwise the first difference: episode (1-based),
  // step (0 = after reset), field, the recorded and the replayed value.
  std::string first_difference;
};

// Replays every episode (one JSON object per element of `lines`, the recording format of
// docs/DRP.md) on the maps in maps_dir/map_NAME/, comparing floats to `tolerance`. Stops at the
// first episode that differs. Throws std::runtime_error on a malformed recording or map.
ReplayReport Replay(const std::vector<std::string>& lines, const std::string& maps_dir,
                    double tolerance = 1e-6);

}  // namespace skylane::drp
