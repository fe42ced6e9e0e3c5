// A reservation table of timed paths: busy times per node and flights per directed edge, queried as
// safe intervals.
#pragma once

#include <limits>
#include <vector>

#include "common/core/graph.h"
#include "common/core/types.h"
#include "common/paths/path_checker.h"

namespace skylane {

// A time no plan reaches: the end of an unbounded interval (a parked drone, a free node).
constexpr int kForever = std::numeric_limits<int>::max() / 4;

// Times lo..hi inclusive (hi may be kForever).
struct TimeInterval {
  int lo = 0;
  int hi = 0;
};

// What planned drones occupy (docs/WORLD.md): a node at every time a drone is AT it (its goal
// at its arrival time, or from then on forever when drones park at their goal), and a directed
// edge u->v during the steps s..s+k-1 of a flight that leaves u at time s. A drone may be AT v
// at time t only when no reserved drone is; it may fly u->v during steps s..s+k-1 only when no
// reserved flight v->u shares one of those steps (same-direction flights never conflict).
class ReservationTable {
 public:
  explicit ReservationTable(const Graph& graph);

  void Clear();
  // Reserves a well-formed path that ends AT its goal (the planner's own output).
  void Reserve(const TimedPath& path, bool park_at_goal);
  // Removes the reservations of a path reserved before with the same park_at_goal (throws
  // std::logic_error when one of them is not there).
  void Unreserve(const TimedPath& path, bool park_at_goal);

  // Busy intervals of node v, sorted and disjoint: the safe intervals are the gaps between them.
  const std::vector<TimeInterval>& Busy(NodeId v) const { return busy_[v]; }
  // The earliest departure s in [lo, hi] such that flying from->to over edge e (k steps) shares
  // no step s..s+k-1 with a reserved opposite flight; -1 when there is none.
  int EarliestDeparture(NodeId from, NodeId to, EdgeId e, int k, int lo, int hi) const;
  // True when a drone may be AT v during all of [lo, hi].
  bool NodeFree(NodeId v, int lo, int hi) const;
  // True when a well-formed path ending AT its goal conflicts with no reservation (its node
  // times free, no opposite flight sharing a step with one of its flights).
  bool PathFree(const TimedPath& path, bool park_at_goal) const;

 private:
  void AddBusy(NodeId v, TimeInterval busy);
  void AddFlight(NodeId from, NodeId to, TimeInterval steps);
  // Calls busy(node, interval) and flight(from, to, steps) for every reservation of the path.
  template <typename BusyFn, typename FlightFn>
  static void ForEachReservation(const TimedPath& path, bool park_at_goal, BusyFn busy,
                                 FlightFn flight);
  int Direction(EdgeId e, NodeId from) const;  // 0 when from is the edge's u, else 1

  const Graph& graph_;
  std::vector<std::vector<TimeInterval>> busy_;     // per node, sorted by lo
  std::vector<std::vector<TimeInterval>> flights_;  // per (edge, direction), sorted by lo
  std::vector<NodeId> touched_nodes_;
  std::vector<int> touched_flights_;
  std::vector<char> node_touched_, flight_touched_;  // in the touched lists since Clear()
  std::vector<int> edge_flights_;  // per edge: reserved flights over it (both directions)
};

}  // namespace skylane
