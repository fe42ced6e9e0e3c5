// One drone's plan in the optimal solver: waits and whole edge flights with their times.
#pragma once

#include <vector>

#include "common/core/types.h"

namespace skylane::cbs {

// One action in a plan: a wait (from == to, end == start + 1) or a whole edge flight.
struct Move {
  NodeId from = kNoNode;
  NodeId to = kNoNode;
  int start = 0;
  int end = 0;
};
using Plan = std::vector<Move>;

inline int Arrival(const Plan& p) { return p.empty() ? 0 : p.back().end; }

}  // namespace skylane::cbs
