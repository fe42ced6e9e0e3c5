// Replays a recording through the World and reports the first difference: a recording is a
// regression test of the rules that produced it.
#pragma once

#include <string>

#include "common/replay/replay.h"

namespace skylane {

struct ReplayCheck {
  int episodes = 0;
  int steps = 0;
  int identical = 0;       // episodes whose every step matched
  std::string first_diff;  // "episode E step T: FIELD: recorded X, world Y" ("" when none)
  bool ok() const { return first_diff.empty(); }
};

// Resets a World (the header's rules and config) with each episode's task, steps it with the
// recorded actions and compares every drone's position and status, the events and the end.
ReplayCheck CheckReplay(const Replay& replay);

}  // namespace skylane
