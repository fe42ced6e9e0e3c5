#include "common/solver/safe_intervals.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace skylane {
namespace {

bool ByLo(const TimeInterval& a, const TimeInterval& b) { return a.lo < b.lo; }

}  // namespace

ReservationTable::ReservationTable(const Graph& graph)
    : graph_(graph),
      busy_(graph.NumNodes()),
      flights_(2 * static_cast<size_t>(graph.NumEdges())),
      node_touched_(graph.NumNodes(), 0),
      flight_touched_(2 * static_cast<size_t>(graph.NumEdges()), 0),
      edge_flights_(graph.NumEdges(), 0) {}

void ReservationTable::Clear() {
  for (NodeId v : touched_nodes_) {
    busy_[v].clear();
    node_touched_[v] = 0;
  }
  for (int f : touched_flights_) {
    flights_[f].clear();
    flight_touched_[f] = 0;
    edge_flights_[f / 2] = 0;
  }
  touched_nodes_.clear();
  touched_flights_.clear();
}

int ReservationTable::Direction(EdgeId e, NodeId from) const {
  return graph_.edge(e).u == from ? 0 : 1;
}

void ReservationTable::AddBusy(NodeId v, TimeInterval busy) {
  auto& list = busy_[v];
  if (!node_touched_[v]) {
    node_touched_[v] = 1;
    touched_nodes_.push_back(v);
  }
  list.insert(std::upper_bound(list.begin(), list.end(), busy, ByLo), busy);
}

void ReservationTable::AddFlight(NodeId from, NodeId to, TimeInterval steps) {
  const EdgeId e = graph_.FindEdge(from, to);
  const int index = 2 * e + Direction(e, from);
  auto& list = flights_[index];
  if (!flight_touched_[index]) {
    flight_touched_[index] = 1;
    touched_flights_.push_back(index);
  }
  list.insert(std::upper_bound(list.begin(), list.end(), steps, ByLo), steps);
  ++edge_flights_[e];
}

template <typename BusyFn, typename FlightFn>
void ReservationTable::ForEachReservation(const TimedPath& path, bool park_at_goal, BusyFn busy,
                                          FlightFn flight) {
  const auto& s = path.states;
  if (s.empty() || s.back().OnEdge()) {
    throw std::invalid_argument("ReservationTable: a reserved path must end AT a node");
  }
  const int last = static_cast<int>(s.size()) - 1;
  int t = 0;
  while (t <= last) {
    // a run AT node s[t].node from t to run_end
    const NodeId u = s[t].node;
    int run_end = t;
    while (run_end + 1 <= last && !s[run_end + 1].OnEdge() && s[run_end + 1].node == u) ++run_end;
    const bool final_run = run_end == last;
    busy(u, TimeInterval{t, final_run && park_at_goal ? kForever : run_end});
    if (final_run) break;
    // a flight leaving u at run_end, arriving AT the next node
    int arrive = run_end + 1;
    while (s[arrive].OnEdge()) ++arrive;
    flight(u, s[arrive].node, TimeInterval{run_end, arrive - 1});
    t = arrive;
  }
}

void ReservationTable::Reserve(const TimedPath& path, bool park_at_goal) {
  ForEachReservation(
      path, park_at_goal, [this](NodeId v, TimeInterval b) { AddBusy(v, b); },
      [this](NodeId from, NodeId to, TimeInterval f) { AddFlight(from, to, f); });
}

void ReservationTable::Unreserve(const TimedPath& path, bool park_at_goal) {
  auto remove = [](std::vector<TimeInterval>& list, TimeInterval x) {
    auto it = std::lower_bound(list.begin(), list.end(), x, ByLo);
    for (; it != list.end() && it->lo == x.lo; ++it) {
      if (it->hi == x.hi) {
        list.erase(it);
        return;
      }
    }
    throw std::logic_error("ReservationTable::Unreserve: the path was not reserved");
  };
  ForEachReservation(
      path, park_at_goal, [&](NodeId v, TimeInterval b) { remove(busy_[v], b); },
      [&](NodeId from, NodeId to, TimeInterval f) {
        const EdgeId e = graph_.FindEdge(from, to);
        remove(flights_[2 * e + Direction(e, from)], f);
        --edge_flights_[e];
      });
}

int ReservationTable::EarliestDeparture(NodeId from, NodeId /*to*/, EdgeId e, int k, int lo,
                                        int hi) const {
  if (edge_flights_[e] == 0) return lo <= hi ? lo : -1;  // nobody flies this edge
  const auto& flights = flights_[2 * e + (1 - Direction(e, from))];
  int s = lo;
  // Every flight over one edge lasts its k steps, so sorted by start is sorted by end: skip those
  // that end before lo. A flight that does not overlap [s, s+k-1] now cannot overlap it once s
  // has grown, so one pass over the rest finds the earliest departure.
  auto first = std::lower_bound(flights.begin(), flights.end(), lo,
                                [](const TimeInterval& f, int t) { return f.hi < t; });
  for (auto it = first; it != flights.end(); ++it) {
    const TimeInterval& f = *it;
    if (s > hi) return -1;
    if (f.lo > s + k - 1) break;
    if (f.hi >= s) s = f.hi + 1;
  }
  return s <= hi ? s : -1;
}

bool ReservationTable::NodeFree(NodeId v, int lo, int hi) const {
  for (const TimeInterval& b : busy_[v]) {
    if (b.lo > hi) break;
    if (b.hi >= lo) return false;
  }
  return true;
}

bool ReservationTable::PathFree(const TimedPath& path, bool park_at_goal) const {
  bool free = true;
  ForEachReservation(
      path, park_at_goal, [&](NodeId v, TimeInterval b) { free = free && NodeFree(v, b.lo, b.hi); },
      [&](NodeId from, NodeId to, TimeInterval f) {
        if (!free) return;
        const EdgeId e = graph_.FindEdge(from, to);
        const int k = f.hi - f.lo + 1;
        free = EarliestDeparture(from, to, e, k, f.lo, f.lo) == f.lo;
      });
  return free;
}

}  // namespace skylane
