// The first conflict between planned drones (vertex or head-on), and how many there are.
#pragma once

#include <vector>

#include "common/core/types.h"
#include "common/solver/cbs_timeline.h"

namespace skylane::cbs {

struct FoundConflict {
  bool vertex = true;
  DroneId a = kNoDrone, b = kNoDrone;
  int time = 0;        // vertex: time; edge: the first shared step s
  NodeId u = kNoNode;  // vertex node; edge: a flies u->v, b flies v->u
  NodeId v = kNoNode;
  int ta = 0, tb = 0;  // edge: flight start times
};

// Earliest conflict (and the number of conflicting (pair, time) entries, for tie-breaking).
int FindConflicts(const std::vector<Timeline>& tls, bool vanish, FoundConflict* first);

}  // namespace skylane::cbs
