#include "common/policy/fleet_repair.h"

#include <algorithm>
#include <functional>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>

namespace skylane {

namespace {

// Steps left for a drone: the rest of its edge plus d(next, goal), or d(node, goal).
int Remaining(const ShortestPaths& sp, const DroneState& d) {
  if (d.pos.OnEdge()) return d.pos.edge_steps - d.pos.progress + sp.Distance(d.pos.next, d.goal);
  return sp.Distance(d.pos.node, d.goal);
}

Position At(NodeId v) { return Position{v, kNoNode, 0, 0}; }

}  // namespace

FleetRepair::FleetRepair(std::shared_ptr<const ShortestPaths> paths, bool vanish_at_goal,
                         FleetRepairOptions options)
    : paths_(std::move(paths)), vanish_at_goal_(vanish_at_goal), options_(options) {
  if (!paths_) throw std::invalid_argument("FleetRepair needs shortest paths");
  if (options_.horizon < 1 || options_.stuck_steps < 1 || options_.group_steps < 1 ||
      options_.group_steps > options_.stuck_steps) {
    throw std::invalid_argument("FleetRepairOptions: horizon " + std::to_string(options_.horizon) +
                                ", stuck_steps " + std::to_string(options_.stuck_steps) +
                                ", group_steps " + std::to_string(options_.group_steps) +
                                " (need horizon, stuck_steps >= 1, 1 <= group_steps <= "
                                "stuck_steps)");
  }
  // A drone waiting for a flyer on a long edge is not stuck: the thresholds grow with the
  // longest edge (4 and 2 flights of it; road maps: 13 steps, so 64 and 32 hold).
  int longest = 1;
  for (const Edge& e : paths_->graph().edges()) longest = std::max(longest, e.steps);
  options_.stuck_steps = std::max(options_.stuck_steps, 4 * longest);
  options_.group_steps = std::max(options_.group_steps, 2 * longest);
  const size_t n = static_cast<size_t>(paths_->graph().NumNodes());
  width_ = options_.horizon + 1;
  owner_.assign(n * width_, -1);
  owner_stamp_.assign(n * width_, 0);
  seen_.assign(n * width_, 0);
  static_from_.assign(n, 0);
  static_stamp_.assign(n, 0);
  flights_at_.assign(n, {});
  blocked_.assign(n, 0);
}

void FleetRepair::Reset() {
  last_step_ = -1;
  goals_.clear();
  starts_.clear();
  best_remaining_.clear();
  progress_step_.clear();
  retry_after_ = 0;
  active_ = false;
}

void FleetRepair::Abort() {
  if (active_) ++stats_.aborted;
  active_ = false;
  std::fill(pinned_.begin(), pinned_.end(), kNoNode);
}

bool FleetRepair::Observe(int step, std::span<const DroneState> drones) {
  const int n = static_cast<int>(drones.size());
  bool fresh = step <= last_step_ || static_cast<int>(goals_.size()) != n;
  for (int i = 0; !fresh && i < n; ++i) fresh = drones[i].start != starts_[i];
  if (fresh) {
    Reset();
    goals_.assign(n, kNoNode);
    starts_.resize(n);
    best_remaining_.assign(n, kUnreachable);
    progress_step_.assign(n, step);
    for (int i = 0; i < n; ++i) starts_[i] = drones[i].start;
  }
  last_step_ = step;
  for (int i = 0; i < n; ++i) {
    const DroneState& d = drones[i];
    if (d.goal != goals_[i]) {  // a new episode, or a new order (lifelong)
      goals_[i] = d.goal;
      best_remaining_[i] = kUnreachable;
      progress_step_[i] = step;
    }
    if (!d.Active()) continue;
    const int rem = Remaining(*paths_, d);
    if (rem < best_remaining_[i]) {
      best_remaining_[i] = rem;
      progress_step_[i] = step;
    }
  }
  pinned_.assign(n, kNoNode);
  if (active_) {
    const int rel = step - plan_start_;
    bool valid = rel < plan_end_;
    for (int i = 0; valid && i < n; ++i) {
      if (!in_group_[i]) continue;
      const std::vector<Position>& p = path_[i];
      if (drones[i].Active()) {
        valid = rel < static_cast<int>(p.size()) && drones[i].pos == p[rel];
      } else {  // arrived: its plan must have ended at its goal
        valid = !p.empty() && !p.back().OnEdge() && p.back().node == goals_[i];
      }
    }
    if (!valid) {
      if (rel < plan_end_) ++stats_.aborted;
      active_ = false;
    }
  }
  if (!active_ && step >= retry_after_) {
    bool stuck = false;
    for (int i = 0; i < n && !stuck; ++i) {
      stuck = drones[i].Active() && step - progress_step_[i] >= options_.stuck_steps;
    }
    if (stuck) {
      std::vector<DroneId> group;
      for (int i = 0; i < n; ++i) {
        if (drones[i].Active() && step - progress_step_[i] >= options_.group_steps) {
          group.push_back(i);
        }
      }
      if (Plan(step, drones, group)) {
        // The plan ends when its last drone has made its last move: its trailing waits would
        // only keep the others off its nodes.
        plan_end_ = 0;
        for (DroneId d = 0; d < n; ++d) {
          if (!in_group_[d]) continue;
          const std::vector<Position>& p = path_[d];
          int last = static_cast<int>(p.size()) - 1;
          while (last > 0 && p[last - 1] == p[last]) --last;
          plan_end_ = std::max(plan_end_, last);
        }
        active_ = plan_end_ > 0;
        plan_start_ = step;
        if (active_) {
          ++stats_.repairs;
          for (DroneId d : group) stats_.planned_drones += in_group_[d];
        } else {
          retry_after_ = step + options_.retry_steps;  // nobody can move yet
        }
        // The plan's own waits are not a new gridlock: count the stuck time from here.
        for (DroneId d : group) progress_step_[d] = step;
      } else {
        ++stats_.failed;
        retry_after_ = step + options_.retry_steps;
      }
    }
  }
  if (active_) Pins(step, drones);
  return active_;
}

void FleetRepair::Pins(int step, std::span<const DroneState> drones) {
  const int rel = step - plan_start_;
  std::fill(blocked_.begin(), blocked_.end(), 0);
  for (DroneId i = 0; i < static_cast<DroneId>(drones.size()); ++i) {
    if (!in_group_[i] || !drones[i].Active()) continue;
    const std::vector<Position>& p = path_[i];
    for (int t = rel; t < static_cast<int>(p.size()); ++t) {
      if (!p[t].OnEdge()) blocked_[p[t].node] = 1;
    }
    if (drones[i].pos.OnEdge()) {
      pinned_[i] = drones[i].pos.next;  // its flight (marks it as one of the group)
      continue;
    }
    if (rel + 1 < static_cast<int>(p.size())) {
      const Position& next = p[rel + 1];
      pinned_[i] = next.OnEdge() ? next.next : next.node;
    } else {
      pinned_[i] = drones[i].pos.node;
    }
  }
}

bool FleetRepair::Free(NodeId v, int t, DroneId d) const {
  if (static_stamp_[v] == stamp_ && static_from_[v] <= t) return false;
  const size_t idx = static_cast<size_t>(v) * width_ + t;
  return owner_stamp_[idx] != stamp_ || owner_[idx] == d;
}

bool FleetRepair::FlightFree(NodeId from, NodeId to, int lo, int hi, DroneId d) const {
  // An opposite flight to->from sharing a step is a head-on conflict; flights are indexed by the
  // node they enter.
  for (int k : flights_at_[from]) {
    const Flight& f = flights_[k];
    if (f.from == to && f.owner != d && f.lo <= hi && lo <= f.hi) return false;
  }
  return true;
}

bool FleetRepair::Plan(int step, std::span<const DroneState> drones,
                       const std::vector<DroneId>& group) {
  const ShortestPaths& sp = *paths_;
  const int n = static_cast<int>(drones.size());
  in_group_.assign(n, 0);
  for (DroneId d : group) in_group_[d] = 1;
  path_.assign(n, {});
  std::vector<std::pair<int, DroneId>> keyed;
  for (DroneId d : group) keyed.emplace_back(Remaining(sp, drones[d]), d);
  std::sort(keyed.begin(), keyed.end());
  std::vector<DroneId> order;
  for (const auto& [r, d] : keyed) order.push_back(d);
  const auto add_flight = [&](NodeId from, NodeId to, int lo, int hi, DroneId owner) {
    if (flights_at_[to].empty()) flight_nodes_.push_back(to);
    flights_at_[to].push_back(static_cast<int>(flights_.size()));
    flights_.push_back({from, to, lo, hi, owner});
  };
  std::vector<DroneId> fronted;
  for (int attempt = 0; attempt <= options_.restarts; ++attempt) {
    if (++stamp_ == 0) {
      std::fill(owner_stamp_.begin(), owner_stamp_.end(), 0);
      std::fill(static_stamp_.begin(), static_stamp_.end(), 0);
      stamp_ = 1;
    }
    for (NodeId v : flight_nodes_) flights_at_[v].clear();
    flight_nodes_.clear();
    flights_.clear();
    // The others are obstacles where they stand (a flyer at the node it flies toward).
    for (DroneId i = 0; i < n; ++i) {
      const DroneState& d = drones[i];
      const bool present = d.Active() || (d.status == DroneStatus::kArrived && !vanish_at_goal_);
      if (!present) continue;
      const int rest = d.pos.OnEdge() ? d.pos.edge_steps - d.pos.progress : 0;
      if (d.pos.OnEdge()) add_flight(d.pos.node, d.pos.next, 0, rest - 1, in_group_[i] ? i : -1);
      const NodeId v = d.pos.OnEdge() ? d.pos.next : d.pos.node;
      if (!in_group_[i]) {
        static_stamp_[v] = stamp_;
        static_from_[v] = 0;
      } else {
        // A group drone on an edge holds the node it flies toward until it arrives (as the
        // fleet rule reserves it).
        for (int t = 0; t <= rest && t <= options_.horizon; ++t) {
          const size_t idx = static_cast<size_t>(v) * width_ + t;
          owner_stamp_[idx] = stamp_;
          owner_[idx] = i;
        }
      }
    }
    DroneId failed = kNoDrone;
    for (DroneId d : order) {
      if (!Search(d, drones[d])) {
        failed = d;
        break;
      }
      ReservePath(d);
    }
    if (failed == kNoDrone) return true;
    // First to the front; a drone that fails at the front too stays where it is (an obstacle).
    order.erase(std::find(order.begin(), order.end(), failed));
    if (std::find(fronted.begin(), fronted.end(), failed) == fronted.end()) {
      fronted.push_back(failed);
      order.insert(order.begin(), failed);
    } else {
      in_group_[failed] = 0;
    }
  }
  return false;
}

bool FleetRepair::Search(DroneId d, const DroneState& s) {
  const Graph& g = paths_->graph();
  const int horizon = options_.horizon;
  std::vector<Position>& out = path_[d];
  out.clear();
  NodeId start = s.pos.node;
  int t0 = 0;
  if (s.pos.OnEdge()) {
    const int rest = s.pos.edge_steps - s.pos.progress;
    for (int t = 0; t < rest && t <= horizon; ++t) {
      out.push_back(Position{s.pos.node, s.pos.next, s.pos.progress + t, s.pos.edge_steps});
    }
    if (rest > horizon) return true;  // flies past the repair's end
    start = s.pos.next;
    t0 = rest;
  }
  const std::span<const int> h = paths_->DistancesTo(s.goal);
  const bool park = !vanish_at_goal_;
  const auto free_to_end = [&](NodeId v, int t) {
    for (int u = t; u <= horizon; ++u) {
      if (!Free(v, u, d)) return false;
    }
    return true;
  };
  if (++search_stamp_ == 0) {
    std::fill(seen_.begin(), seen_.end(), 0);
    search_stamp_ = 1;
  }
  states_.clear();
  // f = t + d(v, goal): the estimated arrival; a state at the horizon ends the search there (the
  // drone waits until the repair ends), so the first goal or horizon state popped is the best.
  using Item = std::tuple<int, int, int>;  // f, -t (deeper first), state
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const auto push = [&](NodeId v, int t, int parent) {
    const size_t idx = static_cast<size_t>(v) * width_ + t;
    if (seen_[idx] == search_stamp_) return;
    seen_[idx] = search_stamp_;
    states_.push_back({v, t, parent});
    open.emplace(t + h[v], -t, static_cast<int>(states_.size()) - 1);
  };
  if (!Free(start, t0, d)) return false;
  push(start, t0, -1);
  int found = -1;
  bool at_goal = false;
  int64_t expansions = 0;
  while (!open.empty() && expansions < options_.max_expansions) {
    const int k = std::get<2>(open.top());
    open.pop();
    ++expansions;
    const State st = states_[k];
    if (st.v == s.goal) {
      if (!park || free_to_end(st.v, st.t)) {
        found = k;
        at_goal = true;
        break;
      }
      continue;  // an arrival is final: the drone cannot pass through its goal
    }
    if (st.t == horizon) {
      found = k;
      break;
    }
    if (Free(st.v, st.t + 1, d)) push(st.v, st.t + 1, k);
    for (const Neighbor& nb : g.Neighbors(st.v)) {
      const int arrive = st.t + nb.steps;
      if (arrive > horizon || h[nb.node] >= kUnreachable) continue;
      if (!Free(nb.node, arrive, d) || !FlightFree(st.v, nb.node, st.t, arrive - 1, d)) continue;
      push(nb.node, arrive, k);
    }
  }
  const int end = found;
  if (end < 0) return false;
  std::vector<int> chain;
  for (int k = end; k >= 0; k = states_[k].parent) chain.push_back(k);
  std::reverse(chain.begin(), chain.end());
  out.push_back(At(start));  // at t0
  for (size_t c = 1; c < chain.size(); ++c) {
    const State& a = states_[chain[c - 1]];
    const State& b = states_[chain[c]];
    if (a.v != b.v) {
      const int steps = b.t - a.t;
      for (int p = 1; p < steps; ++p) out.push_back(Position{a.v, b.v, p, steps});
    }
    out.push_back(At(b.v));
  }
  if (!at_goal || park) {
    while (static_cast<int>(out.size()) <= horizon) out.push_back(out.back());
  }
  return true;
}

void FleetRepair::ReservePath(DroneId d) {
  const std::vector<Position>& p = path_[d];
  for (int t = 0; t < static_cast<int>(p.size()); ++t) {
    if (p[t].OnEdge()) continue;
    const size_t idx = static_cast<size_t>(p[t].node) * width_ + t;
    owner_stamp_[idx] = stamp_;
    owner_[idx] = d;
    if (t + 1 < static_cast<int>(p.size()) && !(p[t + 1] == p[t])) {
      // a flight leaving p[t].node at t
      int arrive = t + 1;
      while (arrive + 1 < static_cast<int>(p.size()) && p[arrive].OnEdge()) ++arrive;
      const NodeId to = p[arrive].node;
      if (flights_at_[to].empty()) flight_nodes_.push_back(to);
      flights_at_[to].push_back(static_cast<int>(flights_.size()));
      flights_.push_back({p[t].node, to, t, arrive - 1, d});
    }
  }
  if (!vanish_at_goal_ && !p.empty() && !p.back().OnEdge() && p.back().node == goals_[d]) {
    // parked at its goal for good
    const NodeId v = p.back().node;
    int from = static_cast<int>(p.size()) - 1;
    while (from > 0 && p[from - 1] == p.back()) --from;
    if (static_stamp_[v] != stamp_ || static_from_[v] > from) {
      static_stamp_[v] = stamp_;
      static_from_[v] = from;
    }
  }
}

}  // namespace skylane
