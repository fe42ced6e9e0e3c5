#include "common/solver/cbs_conflict.h"

#include <algorithm>

namespace skylane::cbs {

int FindConflicts(const std::vector<Timeline>& tls, bool vanish, FoundConflict* first) {
  const int n = static_cast<int>(tls.size());
  int horizon = 0;
  for (const auto& tl : tls) horizon = std::max(horizon, tl.T());
  auto pos = [&](int i, int t) -> NodeId {
    const Timeline& tl = tls[i];
    if (t <= tl.T()) return tl.at[t];
    return vanish ? kNoNode : tl.goal;
  };
  int count = 0;
  bool found = false;
  for (int t = 1; t <= horizon; ++t) {
    const int s = t - 1;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const Timeline& A = tls[a];
        const Timeline& B = tls[b];
        if (s < A.T() && s < B.T() && A.fly_from[s] != kNoNode && B.fly_from[s] != kNoNode &&
            A.fly_from[s] == B.fly_to[s] && A.fly_to[s] == B.fly_from[s]) {
          ++count;
          if (!found) {
            found = true;
            *first = FoundConflict{
                false, a, b, s, A.fly_from[s], A.fly_to[s], A.fly_start[s], B.fly_start[s]};
          }
        }
        const NodeId pa = pos(a, t);
        if (pa != kNoNode && pa == pos(b, t)) {
          ++count;
          if (!found) {
            found = true;
            *first = FoundConflict{true, a, b, t, pa, kNoNode, 0, 0};
          }
        }
      }
    }
  }
  return count;
}

}  // namespace skylane::cbs
