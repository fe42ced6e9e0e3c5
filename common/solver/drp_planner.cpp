#include "common/solver/drp_planner.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>

#include "common/core/rng.h"

namespace skylane {
namespace {

constexpr int kMaxFlightSteps = 1 << 20;  // a flight longer than this is a broken map

// One drone's plan: its point at every step 0..T, its actions, its arrival step (0: never).
struct Track {
  std::vector<DrpPoint> points;
  std::vector<NodeId> actions;
  int arrival = 0;
};

class Reservations {
 public:
  Reservations(double speed, int horizon) : speed_(speed), horizon_(horizon) {}
  void Add(const Track& t) { tracks_.push_back(&t); }
  // True when a drone at p after step t would be closer than the speed to a planned one.
  bool Conflicts(const DrpPoint& p, int t) const {
    for (const Track* r : tracks_) {
      const DrpPoint& q = r->points[t];
      if (DrpDistance(p.x, p.y, q.x, q.y) < speed_) return true;
    }
    return false;
  }
  // The first step from which a drone parked at p never conflicts up to the horizon.
  int FreeFrom(const DrpPoint& p) const {
    int t = horizon_;
    while (t >= 1 && !Conflicts(p, t)) --t;
    return t + 1;
  }

 private:
  double speed_;
  int horizon_;
  std::vector<const Track*> tracks_;
};

// Space-time A* over (node, step) for one drone against the reservations; false when its goal
// cannot be reached (and kept) within the horizon.
bool PlanOne(const DrpFlights& f, NodeId start, NodeId goal, const Reservations& res, int horizon,
             Track* out) {
  const Graph& g = f.graph();
  const int nv = g.NumNodes();
  if (f.Steps(start, goal) < 0) return false;
  const DrpPoint goal_point = f.Point(goal);
  const int goal_free = res.FreeFrom(goal_point);
  auto index = [&](NodeId v, int t) { return static_cast<size_t>(t) * nv + v; };
  const size_t states = static_cast<size_t>(horizon + 1) * nv;
  std::vector<int32_t> parent(states, -2);     // -2 unseen; -1 the start; else the parent state
  using Entry = std::tuple<int, int, NodeId>;  // f, t, node (smaller t first on equal f)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  auto push = [&](NodeId v, int t, size_t from) {
    const size_t s = index(v, t);
    if (parent[s] != -2) return;
    parent[s] = static_cast<int32_t>(from);
    const int h = f.Steps(v, goal);
    if (h >= 0) open.emplace(t + h, t, v);
  };
  parent[index(start, 0)] = -1;
  open.emplace(f.Steps(start, goal), 0, start);
  if (start == goal && goal_free <= 0) {
    // Already at the goal at step 0 and it stays clear: nothing to do.
  }
  size_t found = states;
  while (!open.empty()) {
    const auto [fv, t, v] = open.top();
    open.pop();
    const size_t here = index(v, t);
    if (v == goal) {
      found = here;
      break;
    }
    if (t + 1 <= horizon && !res.Conflicts(f.Point(v), t + 1)) push(v, t + 1, here);
    for (const Neighbor& nb : g.Neighbors(v)) {
      const auto& flight = f.Flight(v, nb.node);
      const int k = static_cast<int>(flight.size());
      if (t + k > horizon) continue;
      if (nb.node == goal && t + k < goal_free) continue;  // pinned there, it would be hit
      bool clear = true;
      for (int m = 0; m < k && clear; ++m) clear = !res.Conflicts(flight[m], t + 1 + m);
      if (clear) push(nb.node, t + k, here);
    }
  }
  if (found == states) return false;
  // Rebuild the (node, step) chain, then the points and actions of every step.
  std::vector<std::pair<NodeId, int>> chain;
  for (int64_t s = static_cast<int64_t>(found); s >= 0; s = parent[s]) {
    chain.emplace_back(static_cast<NodeId>(s % nv), static_cast<int>(s / nv));
  }
  std::reverse(chain.begin(), chain.end());
  out->points.assign(horizon + 1, goal_point);
  out->actions.assign(horizon, goal);
  out->points[0] = f.Point(start);
  for (size_t c = 0; c + 1 < chain.size(); ++c) {
    const auto [u, t0] = chain[c];
    const auto [w, t1] = chain[c + 1];
    if (u == w) {
      out->points[t1] = f.Point(u);
      out->actions[t0] = u;
      continue;
    }
    const auto& flight = f.Flight(u, w);
    for (int m = 0; m < t1 - t0; ++m) {
      out->points[t0 + 1 + m] = flight[m];
      out->actions[t0 + m] = w;
    }
  }
  out->arrival = chain.back().second;
  return true;
}

}  // namespace

DrpFlights::DrpFlights(std::shared_ptr<const Graph> graph, double speed)
    : graph_(std::move(graph)), speed_(speed) {
  if (!graph_) throw std::invalid_argument("DrpFlights needs a graph");
  if (!(speed_ > 0)) throw std::invalid_argument("DRP speed must be > 0");
  const int nv = graph_->NumNodes();
  flights_.resize(nv);
  for (NodeId u = 0; u < nv; ++u) {
    for (const Neighbor& nb : graph_->Neighbors(u)) {
      const DrpPoint to = Point(nb.node);
      DrpPoint p = Point(u);
      std::vector<DrpPoint> flight;
      while (true) {
        DrpPoint q;
        const bool arrived = DrpMove(p.x, p.y, to.x, to.y, speed_, &q.x, &q.y);
        flight.push_back(q);
        if (arrived || (q.x == to.x && q.y == to.y)) break;
        if (static_cast<int>(flight.size()) >= kMaxFlightSteps) {
          throw std::invalid_argument("DRP flight " + std::to_string(u) + " -> " +
                                      std::to_string(nb.node) + " never arrives");
        }
        p = q;
      }
      flights_[u].push_back(std::move(flight));
    }
  }
  // Fewest steps between every two nodes: Dijkstra from each node over the flight steps.
  steps_.assign(static_cast<size_t>(nv) * nv, -1);
  for (NodeId s = 0; s < nv; ++s) {
    std::vector<int> best(nv, std::numeric_limits<int>::max());
    using Entry = std::pair<int, NodeId>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
    best[s] = 0;
    open.emplace(0, s);
    while (!open.empty()) {
      const auto [d, u] = open.top();
      open.pop();
      if (d != best[u]) continue;
      const auto& nbs = graph_->Neighbors(u);
      for (size_t k = 0; k < nbs.size(); ++k) {
        const int nd = d + static_cast<int>(flights_[u][k].size());
        if (nd < best[nbs[k].node]) {
          best[nbs[k].node] = nd;
          open.emplace(nd, nbs[k].node);
        }
      }
    }
    for (NodeId v = 0; v < nv; ++v) {
      if (best[v] != std::numeric_limits<int>::max()) steps_[s * nv + v] = best[v];
    }
  }
}

const std::vector<DrpPoint>& DrpFlights::Flight(NodeId u, NodeId v) const {
  const auto& nbs = graph_->Neighbors(u);
  for (size_t k = 0; k < nbs.size(); ++k) {
    if (nbs[k].node == v) return flights_[u][k];
  }
  throw std::invalid_argument("no DRP flight " + std::to_string(u) + " -> " + std::to_string(v) +
                              ": not adjacent");
}

int DrpLowerBound(const DrpFlights& flights, const std::vector<NodeId>& starts,
                  const std::vector<NodeId>& goals) {
  int sum = 0;
  for (size_t i = 0; i < starts.size(); ++i) sum += std::max(0, flights.Steps(starts[i], goals[i]));
  return sum;
}

DrpPlan PlanPrioritized(const DrpFlights& flights, const std::vector<NodeId>& starts,
                        const std::vector<NodeId>& goals, const DrpPlannerOptions& options) {
  const int n = static_cast<int>(starts.size());
  if (goals.size() != starts.size()) throw std::invalid_argument("starts and goals differ");
  const int horizon = options.time_limit;
  const int bound = DrpLowerBound(flights, starts, goals);
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return flights.Steps(starts[a], goals[a]) > flights.Steps(starts[b], goals[b]);
  });
  Rng rng(MixSeed(options.seed, static_cast<uint64_t>(n)));
  std::set<std::vector<int>> tried;
  DrpPlan best;
  best.cost = std::numeric_limits<int>::max();
  int attempts = 0;
  for (; attempts < options.max_orders; ++attempts) {
    tried.insert(order);
    std::vector<Track> tracks(n);
    Reservations res(flights.speed(), horizon);
    int failed = -1;
    for (int i : order) {
      if (!PlanOne(flights, starts[i], goals[i], res, horizon, &tracks[i])) {
        failed = i;
        break;
      }
      res.Add(tracks[i]);
    }
    if (failed < 0) {
      int cost = 0;
      for (const Track& t : tracks) cost += t.arrival;
      if (cost < best.cost) {
        best.complete = true;
        best.cost = cost;
        best.arrival.assign(n, 0);
        best.actions.assign(horizon, std::vector<NodeId>(n));
        for (int i = 0; i < n; ++i) {
          best.arrival[i] = tracks[i].arrival;
          for (int t = 0; t < horizon; ++t) best.actions[t][i] = tracks[i].actions[t];
        }
        const int last = *std::max_element(best.arrival.begin(), best.arrival.end());
        best.actions.resize(last);
      }
      if (best.cost == bound) {
        ++attempts;
        break;
      }
    }
    // Next order: the failed drone first, else (or when that order was tried) a shuffle.
    std::vector<int> next = order;
    if (failed >= 0) {
      next.erase(std::find(next.begin(), next.end(), failed));
      next.insert(next.begin(), failed);
    }
    int guard = 0;
    while (tried.count(next) && guard++ < 64) {
      for (int k = n - 1; k > 0; --k) {
        std::swap(next[k], next[static_cast<int>(rng.Uniform(static_cast<uint64_t>(k) + 1))]);
      }
    }
    if (tried.count(next)) break;  // (nearly) every order has been tried
    order = std::move(next);
  }
  best.orders_tried = attempts;
  if (!best.complete) best.cost = 0;
  return best;
}

}  // namespace skylane
