#include "common/solver/safe_intervals.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace skylane {
namespace {

bool ByLo(const TimeInterval& a, const TimeInterval& b) { return a.lo < b.lo; }

}  // namespace

ReservationTable::ReservationTable(const Graph& graph)
    : graph_(graph), busy_(graph.NumNodes()), flights_(2 * static_cast<size_t>(graph.NumEdges())) {}

void ReservationTable::Clear() {
  for (NodeId v : touched_nodes_) busy_[v].clear();
  for (int f : touched_flights_) flights_[f].clear();
  touched_nodes_.clear();
  touched_flights_.clear();
}

int ReservationTable::Direction(EdgeId e, NodeId from) const {
  return graph_.edge(e).u == from ? 0 : 1;
}

void ReservationTable::AddBusy(NodeId v, TimeInterval busy) {
  auto& list = busy_[v];
  if (list.empty()) touched_nodes_.push_back(v);
  list.insert(std::upper_bound(list.begin(), list.end(), busy, ByLo), busy);
}

void ReservationTable::AddFlight(NodeId from, NodeId to, TimeInterval steps) {
  const EdgeId e = graph_.FindEdge(from, to);
  const int index = 2 * e + Direction(e, from);
  auto& list = flights_[index];
  if (list.empty()) touched_flights_.push_back(index);
  list.insert(std::upper_bound(list.begin(), list.end(), steps, ByLo), steps);
}

void ReservationTable::Reserve(const TimedPath& path, bool park_at_goal) {
  const auto& s = path.states;
  if (s.empty() || s.back().OnEdge()) {
    throw std::invalid_argument("ReservationTable::Reserve: a path must end AT a node");
  }
  const int last = static_cast<int>(s.size()) - 1;
  int t = 0;
  while (t <= last) {
    // a run AT node s[t].node from t to run_end
    const NodeId u = s[t].node;
    int run_end = t;
    while (run_end + 1 <= last && !s[run_end + 1].OnEdge() && s[run_end + 1].node == u) ++run_end;
    const bool final_run = run_end == last;
    AddBusy(u, {t, final_run && park_at_goal ? kForever : run_end});
    if (final_run) break;
    // a flight leaving u at run_end, arriving AT the next node
    int arrive = run_end + 1;
    while (s[arrive].OnEdge()) ++arrive;
    AddFlight(u, s[arrive].node, {run_end, arrive - 1});
    t = arrive;
  }
}

int ReservationTable::EarliestDeparture(NodeId from, NodeId /*to*/, EdgeId e, int k, int lo,
                                        int hi) const {
  const int opposite = 2 * e + (1 - Direction(e, from));
  int s = lo;
  // Sorted by start: a flight that does not overlap [s, s+k-1] now cannot overlap it once s has
  // grown, so one pass finds the earliest departure.
  for (const TimeInterval& f : flights_[opposite]) {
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

}  // namespace skylane
