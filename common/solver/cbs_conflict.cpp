#include "common/solver/cbs_conflict.h"

#include <algorithm>

namespace skylane::cbs {

namespace {

// Calls on_conflict(conflict) for every conflicting (pair, time) entry, in order of time.
template <class OnConflict>
void ScanConflicts(const std::vector<Timeline>& tls, bool vanish, OnConflict on_conflict) {
  const int n = static_cast<int>(tls.size());
  int horizon = 0;
  for (const auto& tl : tls) horizon = std::max(horizon, tl.T());
  auto pos = [&](int i, int t) -> NodeId {
    const Timeline& tl = tls[i];
    if (t <= tl.T()) return tl.at[t];
    return vanish ? kNoNode : tl.goal;
  };
  for (int t = 1; t <= horizon; ++t) {
    const int s = t - 1;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const Timeline& A = tls[a];
        const Timeline& B = tls[b];
        if (s < A.T() && s < B.T() && A.fly_from[s] != kNoNode && B.fly_from[s] != kNoNode &&
            A.fly_from[s] == B.fly_to[s] && A.fly_to[s] == B.fly_from[s]) {
          on_conflict(FoundConflict{false, a, b, s, A.fly_from[s], A.fly_to[s], A.fly_start[s],
                                    B.fly_start[s]});
        }
        const NodeId pa = pos(a, t);
        if (pa != kNoNode && pa == pos(b, t)) {
          on_conflict(FoundConflict{true, a, b, t, pa, kNoNode, 0, 0});
        }
      }
    }
  }
}

}  // namespace

int FindConflicts(const std::vector<Timeline>& tls, bool vanish, FoundConflict* first) {
  int count = 0;
  ScanConflicts(tls, vanish, [&](const FoundConflict& c) {
    if (count++ == 0) *first = c;
  });
  return count;
}

std::vector<FoundConflict> ConflictsPerPair(const std::vector<Timeline>& tls, bool vanish,
                                            int* count) {
  const int n = static_cast<int>(tls.size());
  std::vector<char> seen(static_cast<size_t>(n) * n, 0);
  std::vector<FoundConflict> out;
  *count = 0;
  ScanConflicts(tls, vanish, [&](const FoundConflict& c) {
    ++*count;
    char& s = seen[static_cast<size_t>(c.a) * n + c.b];
    if (!s) {
      s = 1;
      out.push_back(c);
    }
  });
  return out;
}

std::array<Constraint, 2> SplitConflict(const Graph& g, const FoundConflict& fc) {
  if (fc.vertex) {
    return {Constraint{true, fc.a, fc.u, kNoNode, fc.time, fc.time},
            Constraint{true, fc.b, fc.u, kNoNode, fc.time, fc.time}};
  }
  const int k = g.Steps(fc.u, fc.v);
  return {Constraint{false, fc.a, fc.u, fc.v, fc.ta, fc.tb + k - 1},
          Constraint{false, fc.b, fc.v, fc.u, fc.tb, fc.ta + k - 1}};
}

}  // namespace skylane::cbs
