// The first conflict between planned drones (vertex or head-on), and how many there are.
#pragma once

#include <array>
#include <vector>

#include "common/core/graph.h"
#include "common/core/types.h"
#include "common/solver/cbs_constraint.h"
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

// The earliest conflict of every conflicting pair (a < b), in order of time; the total count of
// conflicting (pair, time) entries, as FindConflicts, in *count.
std::vector<FoundConflict> ConflictsPerPair(const std::vector<Timeline>& tls, bool vanish,
                                            int* count);

// The two constraints that split a conflict (one per drone): a vertex conflict forbids each
// drone the node at that time; a head-on conflict forbids each drone starting its flight at any
// time that would still meet the other's flight.
std::array<Constraint, 2> SplitConflict(const Graph& g, const FoundConflict& fc);

}  // namespace skylane::cbs
