#include "common/policy/fleet_step.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>

namespace skylane {

namespace {

uint64_t FlightKey(NodeId from, NodeId to) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(from)) << 32) | static_cast<uint32_t>(to);
}

// Steps left for a drone (the paper's priority key): the rest of its edge plus d(next, goal), or
// d(node, goal).
int Remaining(const ShortestPaths& sp, const DroneState& d) {
  if (d.pos.OnEdge()) return d.pos.edge_steps - d.pos.progress + sp.Distance(d.pos.next, d.goal);
  return sp.Distance(d.pos.node, d.goal);
}

// With vanish-at-goal, a drone AT u may take v although drone f (the claimant) is flying toward
// it, when f is the only drone flying toward v and either v is f's goal and the drone arrives
// after f (f will have vanished), or v is the drone's own goal and it arrives first (it vanishes
// before f arrives).
bool PassesVanishingFlyer(const Graph& g, std::span<const DroneState> drones,
                          const std::vector<uint64_t>& flights, DroneId f, DroneId i, NodeId v) {
  if (f < 0) return false;
  const DroneState& fly = drones[f];
  if (!fly.pos.OnEdge() || fly.pos.next != v) return false;  // a decided drone's claim
  int inbound = 0;
  for (const Neighbor& nb : g.Neighbors(v)) {
    const auto [lo, hi] = std::equal_range(flights.begin(), flights.end(), FlightKey(nb.node, v));
    inbound += static_cast<int>(hi - lo);
  }
  if (inbound != 1) return false;
  const int flyer_left = fly.pos.edge_steps - fly.pos.progress;
  const int mine = g.Steps(drones[i].pos.node, v);
  return (fly.goal == v && mine > flyer_left) || (drones[i].goal == v && mine < flyer_left);
}

}  // namespace

FleetStep::FleetStep(std::shared_ptr<const ShortestPaths> paths, bool vanish_at_goal)
    : paths_(std::move(paths)), vanish_at_goal_(vanish_at_goal) {
  if (!paths_) throw std::invalid_argument("FleetStep needs shortest paths");
  const size_t n = static_cast<size_t>(paths_->graph().NumNodes());
  occupant_.assign(n, kNoDrone);
  claim_.assign(n, kNoDrone);
  occ_stamp_.assign(n, 0);
  claim_stamp_.assign(n, 0);
  path_stamp_.assign(n, 0);
  seen_stamp_.assign(n, 0);
  esc_dist_.assign(n, 0);
  esc_hop_.assign(n, kNoNode);
  FindDeadEnds();
}

void FleetStep::FindDeadEnds() {
  // Tarjan's bridges with subtree sizes and degree sums, iteratively (road maps are long chains).
  // A bridge splits its component in two; a side that is a tree (no cycle: its degree sum, the
  // bridge included, is 2 * nodes - 1) is a dead end, where drones cannot get past each other but
  // at a fork and a drone pushed in has to come back past its pusher. When both sides are trees
  // the smaller one is the dead end (the child's on a tie). A side with a cycle is not.
  const Graph& g = paths_->graph();
  const int n = g.NumNodes();
  std::vector<int> tin(n, -1), low(n, 0), size(n, 1), degrees(n, 0);
  struct Frame {
    NodeId node;
    EdgeId via;   // the tree edge it was reached by
    size_t next;  // next neighbour to look at
  };
  std::vector<Frame> stack;
  std::vector<std::pair<NodeId, NodeId>> bridges;  // (parent, child) in this component
  int clock = 0;
  dead_end_entries_.clear();
  for (NodeId root = 0; root < n; ++root) {
    if (tin[root] >= 0) continue;
    bridges.clear();
    tin[root] = low[root] = clock++;
    degrees[root] = static_cast<int>(g.Neighbors(root).size());
    stack.push_back({root, kNoEdge, 0});
    while (!stack.empty()) {
      Frame& f = stack.back();
      const std::vector<Neighbor>& nbs = g.Neighbors(f.node);
      if (f.next < nbs.size()) {
        const Neighbor& nb = nbs[f.next++];
        if (nb.edge == f.via) continue;
        if (tin[nb.node] >= 0) {
          low[f.node] = std::min(low[f.node], tin[nb.node]);
        } else {
          tin[nb.node] = low[nb.node] = clock++;
          degrees[nb.node] = static_cast<int>(g.Neighbors(nb.node).size());
          stack.push_back({nb.node, nb.edge, 0});
        }
        continue;
      }
      const NodeId child = f.node;
      stack.pop_back();
      if (stack.empty()) break;
      const NodeId parent = stack.back().node;
      low[parent] = std::min(low[parent], low[child]);
      size[parent] += size[child];
      degrees[parent] += degrees[child];
      if (low[child] > tin[parent]) bridges.emplace_back(parent, child);
    }
    const int total = size[root];
    const int total_degrees = degrees[root];
    for (const auto& [parent, child] : bridges) {
      const int rest = total - size[child];
      const bool child_tree = degrees[child] == 2 * size[child] - 1;
      const bool rest_tree = total_degrees - degrees[child] == 2 * rest - 1;
      if (child_tree && (!rest_tree || size[child] <= rest)) {
        dead_end_entries_.push_back(FlightKey(parent, child));
      } else if (rest_tree) {
        dead_end_entries_.push_back(FlightKey(child, parent));
      }
    }
  }
  std::sort(dead_end_entries_.begin(), dead_end_entries_.end());
}

uint32_t FleetStep::NextSearchStamp() {
  if (++search_stamp_ == 0) {  // wrapped: every old mark must read as unvisited again
    std::fill(path_stamp_.begin(), path_stamp_.end(), 0);
    std::fill(seen_stamp_.begin(), seen_stamp_.end(), 0);
    search_stamp_ = 1;
  }
  return search_stamp_;
}

int FleetStep::Escape(DroneId a, DroneId b, NodeId* hop) {
  const Graph& g = paths_->graph();
  const uint32_t mark = NextSearchStamp();
  const NodeId pa = drones_[a].pos.node;
  const NodeId pb = drones_[b].pos.node;
  const std::span<const int> db = paths_->DistancesTo(drones_[b].goal);
  // Nodes on some shortest path of b: reachable from pb along tight edges.
  std::vector<NodeId> stack{pb};
  path_stamp_[pb] = mark;
  while (!stack.empty()) {
    const NodeId x = stack.back();
    stack.pop_back();
    for (const Neighbor& nb : g.Neighbors(x)) {
      if (path_stamp_[nb.node] != mark && Tight(x, nb.node, nb.steps, db)) {
        path_stamp_[nb.node] = mark;
        stack.push_back(nb.node);
      }
    }
  }
  using Item = std::pair<int, NodeId>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  seen_stamp_[pa] = mark;
  esc_dist_[pa] = 0;
  esc_hop_[pa] = kNoNode;
  heap.emplace(0, pa);
  while (!heap.empty()) {
    const auto [dx, x] = heap.top();
    heap.pop();
    if (dx > esc_dist_[x]) continue;
    if (x != pa && path_stamp_[x] != mark) {
      *hop = esc_hop_[x];
      return dx;
    }
    for (const Neighbor& nb : g.Neighbors(x)) {
      const NodeId y = nb.node;
      if (y == pb || y == pa || Blocked(y)) continue;
      if (OccupantAt(y) != kNoDrone || ClaimAt(y) != kNoDrone) continue;
      if (x == pa && InFlight(y, pa)) continue;
      const int dy = dx + nb.steps;
      if (seen_stamp_[y] != mark || dy < esc_dist_[y]) {
        seen_stamp_[y] = mark;
        esc_dist_[y] = dy;
        esc_hop_[y] = x == pa ? y : esc_hop_[x];
        heap.emplace(dy, y);
      }
    }
  }
  *hop = kNoNode;
  return kUnreachable;
}

bool FleetStep::Shift(DroneId d, NodeId avoid) {
  const Graph& g = paths_->graph();
  const uint32_t mark = NextSearchStamp();
  const NodeId s = drones_[d].pos.node;
  shift_queue_.clear();
  shift_queue_.push_back(s);
  seen_stamp_[s] = mark;
  esc_hop_[s] = kNoNode;
  NodeId target = kNoNode;
  for (size_t head = 0; head < shift_queue_.size() && target == kNoNode; ++head) {
    const NodeId x = shift_queue_[head];
    if (shift_queue_.size() > kShiftLimit) break;
    for (const Neighbor& nb : g.Neighbors(x)) {
      const NodeId y = nb.node;
      if (y == avoid || seen_stamp_[y] == mark || Blocked(y)) continue;
      if (ClaimAt(y) != kNoDrone || InFlight(y, x)) continue;
      const DroneId occ = OccupantAt(y);
      if (occ == kParked) continue;
      if (occ >= 0 && decided_[occ]) {
        const NodeId a = (*actions_)[occ];
        if (a == y || a == x) continue;  // it waits there, or it comes this way (a swap)
      }
      seen_stamp_[y] = mark;
      esc_hop_[y] = x;                         // parent
      if (occ == kNoDrone || decided_[occ]) {  // free, or its drone leaves: the end of the shift
        target = y;
        break;
      }
      shift_queue_.push_back(y);
    }
  }
  if (target == kNoNode) return false;
  // Every drone on the path moves one node toward the target, the last one first (it follows).
  for (NodeId y = target; esc_hop_[y] != kNoNode; y = esc_hop_[y]) {
    const NodeId x = esc_hop_[y];
    const DroneId mover = x == s ? d : OccupantAt(x);
    Set(mover, y);
    Claim(y, mover);
  }
  return true;
}

void FleetStep::Claim(NodeId v, DroneId d) {
  undo_.push_back({Undo::kClaim, v, claim_stamp_[v], claim_[v]});
  claim_stamp_[v] = stamp_;
  claim_[v] = d;
}

void FleetStep::Unclaim(NodeId v) {
  undo_.push_back({Undo::kClaim, v, claim_stamp_[v], claim_[v]});
  claim_stamp_[v] = 0;
}

void FleetStep::Set(DroneId i, NodeId action) {
  undo_.push_back({Undo::kDrone, i, static_cast<uint32_t>(decided_[i]), (*actions_)[i]});
  decided_[i] = 1;
  (*actions_)[i] = action;
}

void FleetStep::Rollback(size_t mark) {
  while (undo_.size() > mark) {
    const Undo& e = undo_.back();
    if (e.kind == Undo::kClaim) {
      claim_stamp_[e.index] = e.stamp;
      claim_[e.index] = e.value;
    } else {
      decided_[e.index] = static_cast<char>(e.stamp);
      (*actions_)[e.index] = e.value;
    }
    undo_.pop_back();
  }
}

bool FleetStep::InFlight(NodeId from, NodeId to) const {
  return std::binary_search(flights_.begin(), flights_.end(), FlightKey(from, to));
}

bool FleetStep::DecidePinned(const Pins& pins) {
  // The plan was made under the world's rules (a node is free when a drone is AT it, flights
  // head-on never share a step), so a pinned drone may start a long flight toward a node that
  // another pinned drone still holds or flies toward; what the plan cannot have made is checked
  // again: a move into a node held or claimed by a drone off the plan, a head-on flight, a swap
  // over a one-step edge.
  const auto pinned = [&](DroneId d) { return d >= 0 && pins.action[d] != kNoNode; };
  for (DroneId i = 0; i < static_cast<DroneId>(drones_.size()); ++i) {
    const NodeId a = pins.action[i];
    if (a == kNoNode || decided_[i]) continue;
    const NodeId u = drones_[i].pos.node;
    const DroneId claim = ClaimAt(a);
    if (claim != kNoDrone && claim != i && !pinned(claim)) return false;
    if (a != u) {
      if (InFlight(a, u)) return false;
      const DroneId occ = OccupantAt(a);
      if (occ == kParked || (occ >= 0 && !pinned(occ))) return false;
      if (occ >= 0) {
        const NodeId next = pins.action[occ];
        if (next == u || (next == a && paths_->graph().Steps(u, a) == 1)) return false;
      }
    }
    Set(i, a);
    Claim(a, i);
  }
  return true;
}

bool FleetStep::Decide(std::span<const DroneState> drones, std::vector<NodeId>* actions,
                       const Pins* pins) {
  drones_ = drones;
  actions_ = actions;
  blocked_ = {};
  const int n = static_cast<int>(drones.size());
  actions->assign(n, kNoNode);
  decided_.assign(n, 1);
  if (++stamp_ == 0) {  // wrapped: clear the stamps once
    std::fill(occ_stamp_.begin(), occ_stamp_.end(), 0);
    std::fill(claim_stamp_.begin(), claim_stamp_.end(), 0);
    stamp_ = 1;
  }
  flights_.clear();
  order_.clear();
  undo_.clear();
  for (DroneId i = 0; i < n; ++i) {
    const DroneState& d = drones[i];
    if (d.pos.OnEdge()) {
      (*actions)[i] = d.pos.next;
      if (d.Active()) {
        flights_.push_back(FlightKey(d.pos.node, d.pos.next));
        Claim(d.pos.next, i);  // reserved until it arrives
      }
      continue;
    }
    (*actions)[i] = d.pos.node;
    if (d.Active()) {
      occ_stamp_[d.pos.node] = stamp_;
      occupant_[d.pos.node] = i;
      decided_[i] = 0;
      order_.push_back(i);
    } else if (d.status == DroneStatus::kArrived && !vanish_at_goal_) {
      occ_stamp_[d.pos.node] = stamp_;
      if (idle_yield_) {
        // Lifelong make-way: an idle drone decides last (it waits unless pushed) and can be
        // pushed off its node like any undecided drone.
        occupant_[d.pos.node] = i;
        decided_[i] = 0;
        order_.push_back(i);
      } else {
        occupant_[d.pos.node] = kParked;
      }
    }
  }
  std::sort(flights_.begin(), flights_.end());
  std::vector<std::pair<int, DroneId>> keyed;
  keyed.reserve(order_.size());
  for (DroneId i : order_) {
    const bool idle = drones[i].status == DroneStatus::kArrived;  // only with idle_yield_
    keyed.emplace_back(idle ? std::numeric_limits<int>::max() : Remaining(*paths_, drones[i]), i);
  }
  std::sort(keyed.begin(), keyed.end());
  priority_.assign(n, n);
  for (size_t r = 0; r < keyed.size(); ++r) priority_[keyed[r].second] = static_cast<int>(r);
  bool pinned_ok = true;
  if (pins != nullptr) {
    if (pins->action.size() != static_cast<size_t>(n) || pins->blocked.size() != occupant_.size()) {
      throw std::invalid_argument("FleetStep::Decide: pins for " +
                                  std::to_string(pins->action.size()) + " drones and " +
                                  std::to_string(pins->blocked.size()) + " nodes, expected " +
                                  std::to_string(n) + " and " + std::to_string(occupant_.size()));
    }
    const size_t mark = undo_.size();
    pinned_ok = DecidePinned(*pins);
    if (pinned_ok) {
      blocked_ = pins->blocked;
    } else {
      Rollback(mark);  // the rule decides every drone
    }
  }
  for (const auto& [remaining, i] : keyed) {
    if (!decided_[i]) Push(i, false);
  }
  blocked_ = {};
  return pinned_ok;
}

bool FleetStep::Push(DroneId i, bool must_leave, NodeId avoid) {
  const DroneState& me = drones_[i];
  const NodeId u = me.pos.node;
  const std::span<const int> dist = paths_->DistancesTo(me.goal);
  // (estimated arrival, held by another drone, is the wait, node)
  using Candidate = std::tuple<int64_t, int, int, NodeId>;
  Candidate buf[64];
  std::vector<Candidate> heap_buf;
  const std::vector<Neighbor>& nbs = paths_->graph().Neighbors(u);
  Candidate* cands = buf;
  if (nbs.size() + 1 > std::size(buf)) {
    heap_buf.resize(nbs.size() + 1);
    cands = heap_buf.data();
  }
  size_t count = 0;
  for (const Neighbor& nb : nbs) {
    if (nb.node == avoid || Blocked(nb.node)) continue;
    const DroneId occ = OccupantAt(nb.node);
    cands[count++] = {static_cast<int64_t>(nb.steps) + dist[nb.node], occ != kNoDrone ? 1 : 0, 0,
                      nb.node};
  }
  if (!must_leave) cands[count++] = {1 + static_cast<int64_t>(dist[u]), 0, 1, u};
  std::sort(cands, cands + count);
  const DroneId pusher = must_leave ? ClaimAt(u) : kNoDrone;  // who claimed this drone's node
  Set(i, u);
  for (size_t c = 0; c < count; ++c) {
    const NodeId v = std::get<3>(cands[c]);
    if (v == u) {
      const DroneId claim = ClaimAt(u);
      if (claim != kNoDrone && claim != i) continue;  // someone flies in: waiting is unsafe
      Set(i, u);
      Claim(u, i);
      return true;
    }
    if (ClaimAt(v) != kNoDrone &&  // reserved: a drone flies toward it or decided for it
        !(vanish_at_goal_ &&
          PassesVanishingFlyer(paths_->graph(), drones_, flights_, ClaimAt(v), i, v))) {
      continue;
    }
    if (InFlight(v, u)) continue;  // head-on with a drone on v->u
    const DroneId occ = OccupantAt(v);
    if (occ == kParked) continue;
    if (occ != kNoDrone && decided_[occ] && (*actions_)[occ] == u) continue;  // a swap
    if (EntersDeadEnd(u, v)) {
      const int k = paths_->graph().Steps(u, v);
      if (must_leave && pusher >= 0 && Tight(u, v, k, paths_->DistancesTo(drones_[pusher].goal)) &&
          Tight(v, u, k, dist)) {
        // Pushed ahead of a drone heading into a dead end this drone must come out of again.
        continue;
      }
      if (occ >= 0 && !decided_[occ] && Tight(v, u, k, paths_->DistancesTo(drones_[occ].goal))) {
        // The drone in the dead end must come out through u: it has the right of way (a fixed
        // property of the graph, so the verdict does not flip as a train backs off). Never push
        // it back in; if this drone wants in, it makes way: steps aside, or retreats pushing the
        // drones behind it, and the other comes out.
        if (must_leave || !Tight(u, v, k, dist)) continue;
        const size_t mark = undo_.size();
        NodeId hop = kNoNode;
        if (Escape(i, occ, &hop) < kUnreachable && hop != kNoNode) {
          Set(i, hop);
          Claim(hop, i);
          if (!decided_[occ]) Push(occ, false);
          return true;
        }
        if (Push(i, true, v)) {
          if (!decided_[occ]) Push(occ, false);
          return true;
        }
        Rollback(mark);
        if (Shift(i, v)) {
          if (!decided_[occ]) Push(occ, false);
          return true;
        }
        Rollback(mark);
        continue;
      }
    }
    if (EntersDeadEnd(v, u) && !must_leave && occ >= 0 && !decided_[occ] &&
        Tight(u, v, paths_->graph().Steps(u, v), dist) &&
        Tight(v, u, paths_->graph().Steps(u, v), paths_->DistancesTo(drones_[occ].goal))) {
      // This drone comes out of a dead end and the other wants in: push it back; never retreat
      // deeper.
      const size_t mark = undo_.size();
      Set(i, v);
      Claim(v, i);
      if (Push(occ, true)) return true;
      Rollback(mark);
      Set(i, v);
      Claim(v, i);
      if (Shift(occ, u)) return true;
      Rollback(mark);
      continue;
    }
    if (!must_leave && occ >= 0 && !decided_[occ] &&
        Tight(u, v, paths_->graph().Steps(u, v), dist)) {
      const std::span<const int> dj = paths_->DistancesTo(drones_[occ].goal);
      if (Tight(v, u, paths_->graph().Steps(u, v), dj)) {
        // A standoff where the other drone cannot get off this drone's way (a dead end, or
        // nothing free around it): this one steps aside along its escape route, if it has one.
        NodeId hop_i = kNoNode, hop_j = kNoNode;
        const bool j_stuck = Escape(occ, i, &hop_j) >= kUnreachable;
        if (j_stuck && Escape(i, occ, &hop_i) < kUnreachable && hop_i != kNoNode) {
          Set(i, hop_i);
          Claim(hop_i, i);
          if (!decided_[occ]) Push(occ, false);  // it follows into u (if nothing better)
          return true;
        }
        if (j_stuck) {
          // Neither has a free escape. Push the other back; if that fails (it is boxed in by
          // drones that cannot make way either), retreat instead, pushing whoever stands behind
          // this drone, and let the other come out through u.
          const size_t mark = undo_.size();
          Set(i, v);
          Claim(v, i);
          if (Push(occ, true)) return true;
          Rollback(mark);
          if (Push(i, true, v)) {
            if (!decided_[occ]) Push(occ, false);
            return true;
          }
          Rollback(mark);
          // The depth-first pushes give up on drones they touched; a breadth-first chain to the
          // nearest free node does not: shift the other back, or this drone away.
          Set(i, v);
          Claim(v, i);
          if (Shift(occ, u)) return true;
          Rollback(mark);
          if (Shift(i, v)) {
            if (!decided_[occ]) Push(occ, false);
            return true;
          }
          Rollback(mark);
          continue;
        }
      }
    }
    const DroneId prior = ClaimAt(v);  // a vanishing flyer's claim, or none
    Set(i, v);
    Claim(v, i);
    if (occ != kNoDrone && !decided_[occ] && !Push(occ, true)) {
      // It could not make way (it waits at v now and holds the claim).
      if (ClaimAt(v) == i) {
        if (prior != kNoDrone) {
          Claim(v, prior);
        } else {
          Unclaim(v);
        }
      }
      continue;
    }
    return true;
  }
  // Nothing worked: wait (a failed push leaves every drone it touched waiting, so u is free).
  Set(i, u);
  Claim(u, i);
  return false;
}

}  // namespace skylane
