#include "common/drp/drp_space_time.h"

#include <algorithm>
#include <limits>
#include <queue>
#include <tuple>

#include "common/drp/drp_episode.h"

namespace skylane {

DrpPlaces::DrpPlaces(const DrpFlights& f) : f_(f) {
  const Graph& g = f.graph();
  const int nv = g.NumNodes();
  for (NodeId v = 0; v < nv; ++v) Add(f.Point(v), v, kNoNode, kNoNode, 0);
  first_.resize(nv);
  for (NodeId u = 0; u < nv; ++u) {
    for (const Neighbor& nb : g.Neighbors(u)) {
      const auto& flight = f.Flight(u, nb.node);
      const int k = static_cast<int>(flight.size());
      int previous = -1;
      for (int m = 0; m + 1 < k; ++m) {
        const int id = Add(flight[m], kNoNode, u, nb.node, k - 1 - m);
        if (previous >= 0) next_[previous] = id;
        if (m == 0) first_[u].push_back(id);
        previous = id;
      }
      if (previous >= 0) {
        next_[previous] = nb.node;
      } else {
        first_[u].push_back(nb.node);  // a one-step flight
      }
    }
  }
  const int np = size();
  near_.resize(np);
  for (int p = 0; p < np; ++p) {
    for (int q = 0; q < np; ++q) {
      if (DrpCollide(point_[p].x, point_[p].y, point_[q].x, point_[q].y)) {
        near_[p].push_back(q);
      }
    }
  }
}

int DrpPlaces::Add(DrpPoint pt, NodeId node, NodeId from, NodeId toward, int left) {
  point_.push_back(pt);
  node_.push_back(node);
  from_.push_back(from);
  toward_.push_back(toward);
  left_.push_back(left);
  next_.push_back(-1);
  return static_cast<int>(point_.size()) - 1;
}

int DrpPlaces::Remaining(int p, NodeId goal) const {
  if (node_[p] != kNoNode) return f_.Steps(node_[p], goal);
  const int rest = f_.Steps(toward_[p], goal);
  return rest < 0 ? -1 : left_[p] + rest;
}

NodeId DrpPlaces::Action(int p, int q) const {
  if (p == q) return node_[p] != kNoNode ? node_[p] : from_[p];  // mid-edge: unavailable, waits
  if (node_[p] == kNoNode) return toward_[p];
  return node_[q] != kNoNode ? node_[q] : toward_[q];
}

DrpOccupancy::DrpOccupancy(const DrpPlaces& places, int horizon)
    : places_(places),
      horizon_(horizon),
      np_(static_cast<size_t>(places.size())),
      count_(static_cast<size_t>(horizon + 1) * places.size(), 0) {}

void DrpOccupancy::Clear() { std::fill(count_.begin(), count_.end(), 0); }

void DrpOccupancy::Apply(const DrpTrack& track, int delta) {
  for (int t = 0; t <= horizon_; ++t) {
    int32_t* row = &count_[static_cast<size_t>(t) * np_];
    for (int q : places_.Near(track.places[t])) row[q] += delta;
  }
}

bool PlanDrone(const DrpPlaces& places, NodeId start, NodeId goal, int horizon,
               const DrpOccupancy* hard, const DrpOccupancy* soft, bool survive,
               DrpSearchSpace* space, DrpTrack* out) {
  const int np = places.size();
  const size_t states = static_cast<size_t>(horizon + 1) * np;
  if (space->stamp.size() < states) {
    space->stamp.assign(states, 0);
    space->parent.resize(states);
    space->conflicts.resize(states);
    space->generation = 0;
  }
  if (++space->generation == 0) {
    std::fill(space->stamp.begin(), space->stamp.end(), 0);
    space->generation = 1;
  }
  const uint32_t gen = space->generation;
  auto index = [&](int p, int t) { return static_cast<size_t>(t) * np + p; };
  auto blocked = [&](int p, int t) { return hard != nullptr && hard->Count(p, t) > 0; };
  auto cost_at = [&](int p, int t) { return soft != nullptr ? soft->Count(p, t) : 0; };
  // The goal: clear of `hard` from goal_free on; the soft collisions of parking there from t on.
  int goal_free = horizon + 1;
  while (goal_free >= 1 && !blocked(goal, goal_free - 1)) --goal_free;
  std::vector<int> parked(horizon + 2, 0);
  for (int t = horizon; t >= 1; --t) parked[t] = parked[t + 1] + cost_at(goal, t);
  const int far = 4 * horizon;  // the heuristic where the goal cannot be reached from
  auto h = [&](int p) {
    const int r = places.Remaining(p, goal);
    return r < 0 ? far : r;
  };
  using Entry = std::tuple<int, int, int, int>;  // f, conflicts, -t (deeper first), place
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  auto push = [&](int p, int t, int64_t from, int c_from) {
    if (t > 0 && blocked(p, t)) return;  // collisions are tested after a step's moves
    const bool at_goal = places.node(p) == goal;
    if (at_goal && t < goal_free) return;  // pinned there, it would be hit
    const int c = c_from + (at_goal ? parked[t] : cost_at(p, t));
    const size_t s = index(p, t);
    if (space->stamp[s] == gen && space->conflicts[s] <= c) return;
    space->stamp[s] = gen;
    space->conflicts[s] = c;
    space->parent[s] = static_cast<int32_t>(from);
    open.emplace(t + h(p), c, -t, p);
  };
  push(start, 0, -1, 0);
  if (space->stamp[index(start, 0)] != gen) return false;  // starts on its goal, which is hit
  int64_t found = -1;
  int64_t nearest = -1;  // survive: the state at the horizon nearest the goal
  std::pair<int, int> nearest_key{std::numeric_limits<int>::max(), 0};
  while (!open.empty()) {
    const auto [fv, c, neg_t, p] = open.top();
    open.pop();
    const int t = -neg_t;
    const size_t here = index(p, t);
    if (space->conflicts[here] != c) continue;  // a better way here was found
    if (places.node(p) == goal) {
      found = static_cast<int64_t>(here);
      break;
    }
    if (t == horizon) {
      const std::pair<int, int> key{h(p), c};
      if (key < nearest_key) {
        nearest_key = key;
        nearest = static_cast<int64_t>(here);
      }
      continue;
    }
    push(p, t + 1, static_cast<int64_t>(here), c);  // wait, at a node or mid-edge
    if (places.node(p) == kNoNode) {
      push(places.next(p), t + 1, static_cast<int64_t>(here), c);
    } else {
      for (int q : places.first(places.node(p))) push(q, t + 1, static_cast<int64_t>(here), c);
    }
  }
  if (found < 0) {
    if (!survive || nearest < 0) return false;
    found = nearest;
  }
  std::vector<int> chain;  // the place after steps 0, 1, ...
  for (int64_t s = found; s >= 0; s = space->parent[s]) chain.push_back(static_cast<int>(s % np));
  std::reverse(chain.begin(), chain.end());
  const int last = static_cast<int>(chain.size()) - 1;
  out->places.assign(horizon + 1, chain[last]);
  std::copy(chain.begin(), chain.end(), out->places.begin());
  out->arrival = places.node(chain[last]) == goal ? last : 0;
  return true;
}

std::vector<std::vector<NodeId>> DrpActions(const DrpPlaces& places,
                                            const std::vector<DrpTrack>& tracks, int steps) {
  std::vector<std::vector<NodeId>> actions(steps, std::vector<NodeId>(tracks.size()));
  for (int t = 0; t < steps; ++t) {
    for (size_t i = 0; i < tracks.size(); ++i) {
      actions[t][i] = places.Action(tracks[i].places[t], tracks[i].places[t + 1]);
    }
  }
  return actions;
}

DrpTrackConflict FirstConflict(const DrpPlaces& places, const std::vector<DrpTrack>& tracks,
                               int last_step) {
  const int n = static_cast<int>(tracks.size());
  for (int t = 1; t <= last_step; ++t) {
    for (int a = 0; a < n; ++a) {
      const DrpPoint& pa = places.point(tracks[a].places[t]);
      for (int b = a + 1; b < n; ++b) {
        const DrpPoint& pb = places.point(tracks[b].places[t]);
        if (DrpCollide(pa.x, pa.y, pb.x, pb.y)) return {t, a, b};
      }
    }
  }
  return {};
}

}  // namespace skylane
