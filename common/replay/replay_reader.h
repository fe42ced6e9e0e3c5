// Reads a skylane.replay.v1 file, checking every field's type and range before use.
#pragma once

#include <cstdint>
#include <string>

#include "common/replay/replay.h"

namespace skylane {

struct ReplayLimits {
  int64_t max_bytes = int64_t{1} << 30;  // the file
  int max_nodes = 1000000;
  int max_drones = 100000;
  int max_steps = 1000000;  // per episode
};

// Throws std::runtime_error "FILE:LINE: what" on anything malformed or out of range.
Replay ReadReplay(const std::string& path, const ReplayLimits& limits = {});
// The same from text already in memory (`what` names it in errors).
Replay ParseReplay(const std::string& text, const std::string& what,
                   const ReplayLimits& limits = {});

}  // namespace skylane
