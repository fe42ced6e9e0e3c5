#include "common/drp/drp_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>

#include "common/core/rng.h"
#include "common/drp/drp_episode.h"
#include "common/drp/drp_space_time.h"

namespace skylane {
namespace {

constexpr int kMaxFlightSteps = 1 << 20;  // a flight longer than this is a broken map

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

namespace {

using Clock = std::chrono::steady_clock;

int TrackCost(const DrpTrack& t, int horizon) { return t.arrival > 0 ? t.arrival : horizon; }

// A collision-free set of tracks and its cost (sum of arrival steps, the horizon for a drone that
// never arrives); cost "infinite" when some drone could not even stay clear of the others.
struct Solution {
  std::vector<DrpTrack> tracks;
  int cost = std::numeric_limits<int>::max();
  int first_failed = -1;  // the first drone in the order that did not arrive (or failed)
};

Solution Evaluate(const DrpPlaces& places, const std::vector<NodeId>& starts,
                  const std::vector<NodeId>& goals, const std::vector<int>& order, int horizon,
                  DrpOccupancy* occ, DrpSearchSpace* space) {
  Solution sol;
  sol.tracks.resize(starts.size());
  occ->Clear();
  int cost = 0;
  for (int i : order) {
    DrpTrack& t = sol.tracks[i];
    if (!PlanDrone(places, starts[i], goals[i], horizon, occ, nullptr, /*survive=*/true, space,
                   &t)) {
      sol.first_failed = i;
      return sol;
    }
    if (t.arrival == 0 && sol.first_failed < 0) sol.first_failed = i;
    cost += TrackCost(t, horizon);
    occ->Add(t);
  }
  sol.cost = cost;
  return sol;
}

}  // namespace

DrpPlan PlanPrioritized(const DrpFlights& flights, const std::vector<NodeId>& starts,
                        const std::vector<NodeId>& goals, const DrpPlannerOptions& options) {
  const DrpPlaces places(flights);
  return PlanPrioritized(places, starts, goals, options);
}

DrpPlan PlanPrioritized(const DrpPlaces& places, const std::vector<NodeId>& starts,
                        const std::vector<NodeId>& goals, const DrpPlannerOptions& options) {
  const DrpFlights& flights = places.flights();
  const int n = static_cast<int>(starts.size());
  if (goals.size() != starts.size()) throw std::invalid_argument("starts and goals differ");
  for (size_t i = 0; i < starts.size(); ++i) {
    if (!flights.graph().ValidNode(starts[i]) || !flights.graph().ValidNode(goals[i])) {
      throw std::invalid_argument("drone " + std::to_string(i) + ": start or goal is not a node");
    }
  }
  if (options.lns_max_group < 2) {
    throw std::invalid_argument("DRP planner: lns_max_group " +
                                std::to_string(options.lns_max_group) + " (at least 2)");
  }
  const auto t0 = Clock::now();
  auto out_of_time = [&] {
    return options.time_budget_seconds > 0 &&
           std::chrono::duration<double>(Clock::now() - t0).count() > options.time_budget_seconds;
  };
  const int horizon = options.time_limit;
  const int bound = DrpLowerBound(flights, starts, goals);
  std::vector<int> alone(n);
  for (int i = 0; i < n; ++i) alone[i] = flights.Steps(starts[i], goals[i]);
  DrpOccupancy occ(places, horizon);
  DrpSearchSpace space;
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return alone[a] > alone[b]; });
  Rng rng(MixSeed(options.seed, static_cast<uint64_t>(n)));
  auto shuffled = [&](std::vector<int> o) {
    for (int k = static_cast<int>(o.size()) - 1; k > 0; --k) {
      std::swap(o[k], o[static_cast<int>(rng.Uniform(static_cast<uint64_t>(k) + 1))]);
    }
    return o;
  };
  // 1. Priority orders: the longest flight first; each drone that lost steps moved to the front;
  // then moves and shuffles around the best order.
  std::set<std::vector<int>> tried;
  std::vector<std::vector<int>> queue = {order};
  Solution best;
  std::vector<int> best_order = order;
  int attempts = 0;
  while (attempts < options.max_orders && !out_of_time()) {
    if (queue.empty()) {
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
    Solution sol = Evaluate(places, starts, goals, order, horizon, &occ, &space);
    if (sol.cost < best.cost) {
      best = std::move(sol);
      best_order = order;
      if (best.cost == bound) break;
      for (int k = n - 1; k >= 1; --k) {
        const int d = order[k];
        if (TrackCost(best.tracks[d], horizon) > alone[d]) {
          std::vector<int> o = order;
          o.erase(o.begin() + k);
          o.insert(o.begin(), d);
          if (!tried.count(o)) queue.push_back(std::move(o));
        }
      }
    } else if (sol.first_failed >= 0 && best.cost == std::numeric_limits<int>::max()) {
      std::vector<int> o = order;
      o.erase(std::find(o.begin(), o.end(), sol.first_failed));
      o.insert(o.begin(), sol.first_failed);
      if (!tried.count(o)) queue.push_back(std::move(o));
    }
  }
  // 2. Large-neighbourhood search around the best: free a drone that lost steps, the drones in
  // the way of its fastest flight and a few at random; replan them in a random order against all
  // the rest; keep the result when it is no worse. Every track avoids every other one, so the
  // solution stays collision-free.
  int lns_done = 0;
  if (best.cost != std::numeric_limits<int>::max() && n >= 2) {
    occ.Clear();
    for (const DrpTrack& t : best.tracks) occ.Add(t);
    DrpTrack ideal;
    std::vector<DrpTrack> replanned(n);
    Solution incumbent = best;  // `best` is the current solution; with a temperature it may worsen
    for (int it = 0; it < options.lns_iterations && incumbent.cost > bound && !out_of_time();
         ++it) {
      ++lns_done;
      std::vector<int> delayed;
      for (int i = 0; i < n; ++i) {
        if (TrackCost(best.tracks[i], horizon) > alone[i]) delayed.push_back(i);
      }
      if (delayed.empty()) break;
      const int d = delayed[rng.Uniform(delayed.size())];
      const int size = std::min(
          n, 2 + static_cast<int>(rng.Uniform(static_cast<uint64_t>(options.lns_max_group - 1))));
      std::vector<char> freed(n, 0);
      std::vector<int> group = {d};
      freed[d] = 1;
      // The drones its fastest flight (fewest collisions) would hit.
      occ.Remove(best.tracks[d]);
      std::vector<int> blockers;
      if (PlanDrone(places, starts[d], goals[d], horizon, nullptr, &occ, true, &space, &ideal)) {
        const int last = TrackCost(ideal, horizon);
        for (int j = 0; j < n; ++j) {
          if (j == d) continue;
          for (int t = 1; t <= last; ++t) {
            const DrpPoint& a = places.point(ideal.places[t]);
            const DrpPoint& b = places.point(best.tracks[j].places[t]);
            if (DrpCollide(a.x, a.y, b.x, b.y)) {
              blockers.push_back(j);
              break;
            }
          }
        }
      }
      occ.Add(best.tracks[d]);
      blockers = shuffled(blockers);
      for (int j : blockers) {
        if (static_cast<int>(group.size()) >= size) break;
        if (rng.Uniform(4) != 0) {  // most of the time: a drone in the way
          freed[j] = 1;
          group.push_back(j);
        }
      }
      while (static_cast<int>(group.size()) < size) {
        const int j = static_cast<int>(rng.Uniform(static_cast<uint64_t>(n)));
        if (!freed[j]) {
          freed[j] = 1;
          group.push_back(j);
        }
      }
      group = shuffled(group);
      int cost = best.cost;
      for (int j : group) {
        occ.Remove(best.tracks[j]);
        cost -= TrackCost(best.tracks[j], horizon);
      }
      size_t planned = 0;
      for (; planned < group.size(); ++planned) {
        const int j = group[planned];
        if (!PlanDrone(places, starts[j], goals[j], horizon, &occ, nullptr, true, &space,
                       &replanned[j])) {
          break;
        }
        cost += TrackCost(replanned[j], horizon);
        occ.Add(replanned[j]);
      }
      const double temperature =
          options.lns_temperature * (1.0 - static_cast<double>(it) / options.lns_iterations);
      const bool keep =
          planned == group.size() &&
          (cost <= best.cost ||
           (temperature > 0 && rng.Bernoulli(std::exp(-(cost - best.cost) / temperature))));
      for (size_t k = 0; k < planned; ++k) {
        if (!keep) occ.Remove(replanned[group[k]]);
      }
      for (int j : group) {
        if (keep) {
          std::swap(best.tracks[j], replanned[j]);
        } else {
          occ.Add(best.tracks[j]);
        }
      }
      if (keep) best.cost = cost;
      if (best.cost < incumbent.cost) incumbent = best;
    }
    best = std::move(incumbent);
  }
  DrpPlan plan;
  plan.orders_tried = attempts;
  plan.lns_iterations = lns_done;
  if (best.cost == std::numeric_limits<int>::max()) return plan;
  plan.cost = best.cost;
  plan.arrival.assign(n, 0);
  plan.complete = true;
  int last = 0;
  for (int i = 0; i < n; ++i) {
    plan.arrival[i] = best.tracks[i].arrival;
    plan.complete = plan.complete && best.tracks[i].arrival > 0;
    last = std::max(last, TrackCost(best.tracks[i], horizon));
  }
  plan.actions = DrpActions(places, best.tracks, last);
  return plan;
}

}  // namespace skylane
