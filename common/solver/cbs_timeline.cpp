#include "common/solver/cbs_timeline.h"

namespace skylane::cbs {

Timeline MakeTimeline(const Plan& p, NodeId start, NodeId goal) {
  Timeline tl;
  const int T = Arrival(p);
  tl.goal = goal;
  tl.at.assign(T + 1, kNoNode);
  tl.fly_from.assign(T, kNoNode);
  tl.fly_to.assign(T, kNoNode);
  tl.fly_start.assign(T, -1);
  tl.at[0] = start;
  for (const Move& m : p) {
    tl.at[m.end] = m.to;
    if (m.from == m.to) continue;
    for (int s = m.start; s < m.end; ++s) {
      tl.fly_from[s] = m.from;
      tl.fly_to[s] = m.to;
      tl.fly_start[s] = m.start;
    }
  }
  return tl;
}

TimedPath ToTimedPath(const Plan& p, NodeId start) {
  TimedPath path;
  path.states.resize(Arrival(p) + 1);
  path.states[0] = Position{start, kNoNode, 0, 0};
  for (const Move& m : p) {
    const int k = m.end - m.start;
    for (int j = 1; j < k; ++j) path.states[m.start + j] = Position{m.from, m.to, j, k};
    path.states[m.end] = Position{m.to, kNoNode, 0, 0};
  }
  return path;
}

}  // namespace skylane::cbs
