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

// Every place a drone can be after a whole step: a node, or the m-th point of a flight u -> v
// (1 <= m < its steps). A drone waits at either (mid-edge by an unavailable action).
class Places {
 public:
  explicit Places(const DrpFlights& f) : f_(f) {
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
  }
  int size() const { return static_cast<int>(point_.size()); }
  const DrpPoint& point(int p) const { return point_[p]; }
  NodeId node(int p) const { return node_[p]; }  // kNoNode in the middle of a flight
  NodeId from(int p) const { return from_[p]; }
  NodeId toward(int p) const { return toward_[p]; }
  int next(int p) const { return next_[p]; }
  const std::vector<int>& first(NodeId u) const { return first_[u]; }  // by Neighbors(u)
  // Fewest steps from place p to the goal.
  int Remaining(int p, NodeId goal) const {
    if (node_[p] != kNoNode) return f_.Steps(node_[p], goal);
    const int rest = f_.Steps(toward_[p], goal);
    return rest < 0 ? -1 : left_[p] + rest;
  }

 private:
  int Add(DrpPoint pt, NodeId node, NodeId from, NodeId toward, int left) {
    point_.push_back(pt);
    node_.push_back(node);
    from_.push_back(from);
    toward_.push_back(toward);
    left_.push_back(left);
    next_.push_back(-1);
    return static_cast<int>(point_.size()) - 1;
  }
  const DrpFlights& f_;
  std::vector<DrpPoint> point_;
  std::vector<NodeId> node_, from_, toward_;
  std::vector<int> left_, next_;
  std::vector<std::vector<int>> first_;
};

// Space-time A* over (place, step) for one drone against the reservations: the earliest arrival
// at its goal that stays clear to the horizon. Without one (`survive`), the plan that stays clear
// to the horizon ending nearest its goal (it never arrives). False when neither exists.
bool PlanOne(const Places& places, NodeId start, NodeId goal, const Reservations& res, int horizon,
             bool survive, Track* out) {
  const int np = places.size();
  const int goal_free = res.FreeFrom(places.point(goal));
  auto index = [&](int p, int t) { return static_cast<size_t>(t) * np + p; };
  const size_t states = static_cast<size_t>(horizon + 1) * np;
  std::vector<int32_t> parent(states, -2);  // -2 unseen; -1 the start; else the parent state
  using Entry = std::tuple<int, int, int>;  // f, -t (deeper first on equal f), place
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  const int far = 4 * horizon;  // the heuristic of a place the goal cannot be reached from
  auto h = [&](int p) {
    const int r = places.Remaining(p, goal);
    return r < 0 ? far : r;
  };
  auto push = [&](int p, int t, size_t from) {
    const size_t s = index(p, t);
    if (parent[s] != -2) return;
    if (res.Conflicts(places.point(p), t)) return;
    if (places.node(p) == goal && t < goal_free) return;  // pinned there, it would be hit
    parent[s] = static_cast<int32_t>(from);
    open.emplace(t + h(p), -t, p);
  };
  parent[index(start, 0)] = -1;
  open.emplace(h(start), 0, start);
  size_t found = states;
  size_t nearest = index(start, 0);  // survive: the state at the horizon nearest the goal
  int nearest_h = std::numeric_limits<int>::max();
  while (!open.empty()) {
    const auto [fv, neg_t, p] = open.top();
    open.pop();
    const int t = -neg_t;
    const size_t here = index(p, t);
    if (places.node(p) == goal) {
      found = here;
      break;
    }
    if (t == horizon) {
      if (h(p) < nearest_h) {
        nearest_h = h(p);
        nearest = here;
      }
      continue;
    }
    push(p, t + 1, here);  // wait, at a node or mid-edge
    if (places.node(p) == kNoNode) {
      push(places.next(p), t + 1, here);
    } else {
      for (int q : places.first(places.node(p))) push(q, t + 1, here);
    }
  }
  if (found == states) {
    if (!survive || nearest_h == std::numeric_limits<int>::max()) return false;
    found = nearest;
  }
  std::vector<int> chain;  // the place at steps 0, 1, ...
  for (int64_t s = static_cast<int64_t>(found); s >= 0; s = parent[s]) {
    chain.push_back(static_cast<int>(s % np));
  }
  std::reverse(chain.begin(), chain.end());
  const int last = static_cast<int>(chain.size()) - 1;
  out->points.assign(horizon + 1, places.point(chain[last]));
  out->actions.assign(horizon, places.node(chain[last]) == goal ? goal : places.from(chain[last]));
  for (int t = 0; t <= last; ++t) out->points[t] = places.point(chain[t]);
  for (int t = 0; t < last; ++t) {
    const int p = chain[t], q = chain[t + 1];
    if (p == q) {  // wait: its own node, or (mid-edge) an unavailable action, the flight's origin
      out->actions[t] = places.node(p) != kNoNode ? places.node(p) : places.from(p);
    } else if (places.node(p) == kNoNode) {
      out->actions[t] = places.toward(p);
    } else {
      out->actions[t] = places.node(q) != kNoNode ? places.node(q) : places.toward(q);
    }
  }
  out->arrival = places.node(chain[last]) == goal ? last : 0;
  return true;
}

// Plans the drones in `order`; the cost counts the horizon for a drone that never arrives, and
// is "infinite" when some drone cannot even stay clear of the others.
struct Evaluation {
  std::vector<Track> tracks;
  int cost = std::numeric_limits<int>::max();
  bool complete = false;
  int first_failed = -1;
};

Evaluation Evaluate(const Places& places, const std::vector<NodeId>& starts,
                    const std::vector<NodeId>& goals, const std::vector<int>& order, double speed,
                    int horizon) {
  Evaluation ev;
  const int n = static_cast<int>(starts.size());
  ev.tracks.resize(n);
  Reservations res(speed, horizon);
  int cost = 0;
  for (int i : order) {
    Track& t = ev.tracks[i];
    if (!PlanOne(places, starts[i], goals[i], res, horizon, /*survive=*/true, &t)) {
      if (ev.first_failed < 0) ev.first_failed = i;
      return ev;
    }
    if (t.arrival == 0 && ev.first_failed < 0) ev.first_failed = i;
    cost += t.arrival > 0 ? t.arrival : horizon;
    res.Add(t);
  }
  ev.cost = cost;
  ev.complete = ev.first_failed < 0;
  return ev;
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
  for (size_t i = 0; i < starts.size(); ++i) {
    if (!flights.graph().ValidNode(starts[i]) || !flights.graph().ValidNode(goals[i])) {
      throw std::invalid_argument("drone " + std::to_string(i) + ": start or goal is not a node");
    }
  }
  const int horizon = options.time_limit;
  const int bound = DrpLowerBound(flights, starts, goals);
  const Places places(flights);
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return flights.Steps(starts[a], goals[a]) > flights.Steps(starts[b], goals[b]);
  });
  Rng rng(MixSeed(options.seed, static_cast<uint64_t>(n)));
  std::set<std::vector<int>> tried;
  std::vector<std::vector<int>> queue = {order};  // orders to try next
  Evaluation best;
  std::vector<int> best_order = order;
  int attempts = 0;
  auto shuffled = [&](std::vector<int> o) {
    for (int k = static_cast<int>(o.size()) - 1; k > 0; --k) {
      std::swap(o[k], o[static_cast<int>(rng.Uniform(static_cast<uint64_t>(k) + 1))]);
    }
    return o;
  };
  while (attempts < options.max_orders) {
    if (queue.empty()) {
      // Around the best order: a delayed drone moved earlier; else a random order.
      std::vector<int> o = best_order;
      if (n >= 2 && rng.Uniform(2) == 0) {
        const int from = 1 + static_cast<int>(rng.Uniform(static_cast<uint64_t>(n - 1)));
        const int to = static_cast<int>(rng.Uniform(static_cast<uint64_t>(from)));
        const int d = o[from];
        o.erase(o.begin() + from);
        o.insert(o.begin() + to, d);
      } else {
        o = shuffled(o);
      }
      int guard = 0;
      while (tried.count(o) && guard++ < 64) o = shuffled(o);
      if (tried.count(o)) break;  // (nearly) every order has been tried
      queue.push_back(std::move(o));
    }
    order = std::move(queue.back());
    queue.pop_back();
    if (!tried.insert(order).second) continue;
    ++attempts;
    Evaluation ev = Evaluate(places, starts, goals, order, flights.speed(), horizon);
    const bool better =
        ev.cost < best.cost || (ev.cost == best.cost && ev.complete && !best.complete);
    if (better) {
      best = std::move(ev);
      best_order = order;
      // Each drone that waited, moved to the front: does it gain more than the others lose?
      for (int k = n - 1; k >= 1; --k) {
        const int d = order[k];
        const Track& t = best.tracks[d];
        if (t.arrival == 0 || t.arrival > flights.Steps(starts[d], goals[d])) {
          std::vector<int> o = order;
          o.erase(o.begin() + k);
          o.insert(o.begin(), d);
          if (!tried.count(o)) queue.push_back(std::move(o));
        }
      }
      if (best.complete && best.cost == bound) break;
    } else if (ev.first_failed >= 0 && !best.complete) {
      std::vector<int> o = order;
      o.erase(std::find(o.begin(), o.end(), ev.first_failed));
      o.insert(o.begin(), ev.first_failed);
      if (!tried.count(o)) queue.push_back(std::move(o));
    }
  }
  // Large-neighbourhood search around the best: free a few drones (one that lost steps and
  // others at random), replan them in a random order against all the rest, keep the result when
  // it is no worse. Every track avoids every other, so the plan stays collision-free.
  if (best.cost != std::numeric_limits<int>::max() && n >= 2) {
    for (int it = 0; it < options.lns_iterations && best.cost > bound; ++it) {
      std::vector<int> delayed;
      for (int i = 0; i < n; ++i) {
        const Track& t = best.tracks[i];
        if (t.arrival == 0 || t.arrival > flights.Steps(starts[i], goals[i])) delayed.push_back(i);
      }
      if (delayed.empty()) break;
      std::vector<char> freed(n, 0);
      std::vector<int> group = {delayed[rng.Uniform(delayed.size())]};
      freed[group[0]] = 1;
      const int size = std::min(n, 2 + static_cast<int>(rng.Uniform(3)));
      while (static_cast<int>(group.size()) < size) {
        const int d = static_cast<int>(rng.Uniform(static_cast<uint64_t>(n)));
        if (!freed[d]) {
          freed[d] = 1;
          group.push_back(d);
        }
      }
      group = shuffled(group);
      Reservations res(flights.speed(), horizon);
      for (int i = 0; i < n; ++i) {
        if (!freed[i]) res.Add(best.tracks[i]);
      }
      std::vector<Track> replanned(n);
      int cost = 0;
      bool ok = true;
      for (int i = 0; i < n && ok; ++i) {
        if (!freed[i]) cost += best.tracks[i].arrival > 0 ? best.tracks[i].arrival : horizon;
      }
      for (int d : group) {
        if (!PlanOne(places, starts[d], goals[d], res, horizon, /*survive=*/true, &replanned[d])) {
          ok = false;
          break;
        }
        cost += replanned[d].arrival > 0 ? replanned[d].arrival : horizon;
        res.Add(replanned[d]);
      }
      if (!ok || cost > best.cost) continue;
      for (int d : group) best.tracks[d] = std::move(replanned[d]);
      best.cost = cost;
      best.complete = std::all_of(best.tracks.begin(), best.tracks.end(),
                                  [](const Track& t) { return t.arrival > 0; });
    }
  }
  DrpPlan plan;
  plan.orders_tried = attempts;
  if (best.tracks.empty() || best.cost == std::numeric_limits<int>::max()) return plan;
  plan.complete = best.complete;
  plan.cost = best.cost;
  plan.arrival.assign(n, 0);
  plan.actions.assign(horizon, std::vector<NodeId>(n));
  int last = 0;
  for (int i = 0; i < n; ++i) {
    const Track& t = best.tracks[i];
    plan.arrival[i] = t.arrival;
    last = std::max(last, t.arrival > 0 ? t.arrival : horizon);
    for (int s = 0; s < horizon; ++s) plan.actions[s][i] = t.actions[s];
  }
  plan.actions.resize(last);
  return plan;
}

}  // namespace skylane
