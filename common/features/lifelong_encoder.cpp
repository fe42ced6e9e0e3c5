#include "common/features/lifelong_encoder.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace skylane {

namespace {
float Clamp(double x, double hi) { return static_cast<float>(std::clamp(x, 0.0, hi)); }
}  // namespace

int RemainingOrderSteps(const ShortestPaths& paths, const DroneState& d,
                        const LifelongOrderView& order) {
  if (!d.Active() || d.goal == kNoNode) return 0;
  int steps = 0;
  NodeId at = d.pos.node;
  if (d.pos.OnEdge()) {
    steps += d.pos.edge_steps - d.pos.progress;
    at = d.pos.next;
  }
  steps += std::min(paths.Distance(at, d.goal), kUnreachable);
  if (order.after_target != kNoNode) {
    steps += std::min(paths.Distance(d.goal, order.after_target), kUnreachable);
  }
  return steps;
}

LifelongEncoder::LifelongEncoder(std::shared_ptr<const ShortestPaths> paths, int hops)
    : paths_(std::move(paths)), hops_(hops) {
  const Graph& g = paths_->graph();
  if (hops < 0) {
    throw std::invalid_argument("lifelong_encoder: hops must be >= 0, got " + std::to_string(hops));
  }
  if (g.NumNodes() == 0) throw std::invalid_argument("lifelong_encoder: the graph is empty");
  slots_ = g.MaxDegree() + 1;
  for (const Edge& e : g.edges()) max_edge_ = std::max<double>(max_edge_, e.steps);
  for (int d : paths_->DistancesTo(0)) {
    if (d < kUnreachable) dist_norm_ = std::max<double>(dist_norm_, d);
  }
  const size_t n = static_cast<size_t>(g.NumNodes());
  at_stamp_.assign(n, 0);
  inbound_stamp_.assign(n, 0);
  into_stamp_.assign(n, 0);
  seen_stamp_.assign(n, 0);
  at_.assign(n, kNoDrone);
  inbound_.assign(n, 0);
  soonest_.assign(n, 0);
  into_.assign(n, 0);
}

void LifelongEncoder::Index(const Observation& obs, std::span<const NodeId> predicted) {
  if (++stamp_ == 0) {  // wrapped: clear every mark once
    std::fill(at_stamp_.begin(), at_stamp_.end(), 0);
    std::fill(inbound_stamp_.begin(), inbound_stamp_.end(), 0);
    std::fill(into_stamp_.begin(), into_stamp_.end(), 0);
    stamp_ = 1;
  }
  for (DroneId j = 0; j < static_cast<DroneId>(obs.drones.size()); ++j) {
    const DroneState& d = obs.drones[j];
    if (d.status == DroneStatus::kCrashed) continue;
    if (d.pos.OnEdge()) {
      const NodeId v = d.pos.next;
      const int left = d.pos.edge_steps - d.pos.progress;
      if (inbound_stamp_[v] != stamp_) {
        inbound_stamp_[v] = stamp_;
        inbound_[v] = 0;
        soonest_[v] = left;
      }
      ++inbound_[v];
      soonest_[v] = std::min(soonest_[v], left);
      continue;
    }
    at_stamp_[d.pos.node] = stamp_;
    at_[d.pos.node] = j;
    if (d.Active() && j < static_cast<DroneId>(predicted.size())) {
      const NodeId to = predicted[j];
      if (to != kNoNode && to != d.pos.node && paths_->graph().ValidNode(to)) {
        if (into_stamp_[to] != stamp_) into_stamp_[to] = stamp_, into_[to] = 0;
        ++into_[to];
      }
    }
  }
}

LifelongEncoder::Ball LifelongEncoder::CountAround(NodeId v, NodeId skip) {
  // A search mark of its own (seen_stamp_), so the per-observation marks stay valid.
  static_assert(sizeof(uint32_t) == 4);
  Ball b;
  const Graph& g = paths_->graph();
  uint32_t mark = ++search_mark_;
  if (mark == 0) {
    std::fill(seen_stamp_.begin(), seen_stamp_.end(), 0);
    mark = search_mark_ = 1;
  }
  frontier_.assign(1, v);
  seen_stamp_[v] = mark;
  for (int depth = 0;; ++depth) {
    next_frontier_.clear();
    for (NodeId x : frontier_) {
      ++b.nodes;
      if (x != skip && Marked(x)) {
        (obs_drones_[at_[x]].Active() ? b.busy : b.idle) += 1;
      }
      if (inbound_stamp_[x] == stamp_) b.busy += inbound_[x];
      if (depth == hops_) continue;
      for (const Neighbor& nb : g.Neighbors(x)) {
        if (seen_stamp_[nb.node] != mark) {
          seen_stamp_[nb.node] = mark;
          next_frontier_.push_back(nb.node);
        }
      }
    }
    if (next_frontier_.empty() || depth == hops_) break;
    std::swap(frontier_, next_frontier_);
  }
  return b;
}

void LifelongEncoder::Encode(const Observation& obs, std::span<const NodeId> legal,
                             std::span<const NodeId> predicted, const LifelongOrderView& order,
                             SparseVector* tau, std::vector<NodeId>* slot_nodes,
                             std::vector<int>* valid) {
  const DroneState& me = obs.me();
  if (me.pos.OnEdge() || !me.Active() || me.goal == kNoNode) {
    throw std::invalid_argument("lifelong_encoder: Encode: drone " + std::to_string(obs.self) +
                                " is not active AT a node with a target");
  }
  const Graph& g = paths_->graph();
  const NodeId u = me.pos.node;
  const std::span<const int> dg = paths_->DistancesTo(me.goal);
  const int du = std::min(dg[u], kUnreachable);
  obs_drones_ = obs.drones;
  Index(obs, predicted);

  // The slots: waiting, then the legal neighbours best first.
  slot_nodes->assign(static_cast<size_t>(slots_), kNoNode);
  valid->clear();
  std::vector<std::pair<int64_t, NodeId>>& moves = moves_;
  moves.clear();
  bool can_wait = false;
  for (NodeId v : legal) {
    if (v == u) {
      can_wait = true;
      continue;
    }
    const EdgeId e = g.ValidNode(v) ? g.FindEdge(u, v) : kNoEdge;
    if (e == kNoEdge) {
      throw std::invalid_argument("lifelong_encoder: Encode: legal action " + std::to_string(v) +
                                  " of drone " + std::to_string(obs.self) +
                                  " is neither its node " + std::to_string(u) + " nor a neighbour");
    }
    moves.emplace_back(static_cast<int64_t>(g.edge(e).steps) + std::min(dg[v], kUnreachable), v);
  }
  std::sort(moves.begin(), moves.end());
  if (can_wait) (*slot_nodes)[0] = u;
  for (size_t k = 0; k < moves.size() && k + 1 < static_cast<size_t>(slots_); ++k) {
    (*slot_nodes)[k + 1] = moves[k].second;
  }
  for (int s = 0; s < slots_; ++s) {
    if ((*slot_nodes)[s] != kNoNode) valid->push_back(s);
  }

  // Drones on an edge toward u (a head-on move for the neighbour they come from).
  heading_to_me_.clear();
  for (const DroneState& d : obs.drones) {
    if (d.status != DroneStatus::kCrashed && d.pos.OnEdge() && d.pos.next == u) {
      heading_to_me_.push_back(d.pos.node);
    }
  }

  tau->Clear();
  const NodeId hinted =
      static_cast<size_t>(obs.self) < predicted.size() ? predicted[obs.self] : kNoNode;
  for (int s = 0; s < slots_; ++s) {
    if ((*slot_nodes)[s] != kNoNode && (*slot_nodes)[s] == hinted) {
      tau->Add(static_cast<uint32_t>(hint_offset() + s), 1.0f);
      break;
    }
  }
  for (int s = 0; s < slots_; ++s) {
    const NodeId v = (*slot_nodes)[s];
    if (v == kNoNode) continue;
    const uint32_t base = static_cast<uint32_t>(slots_ + s * kSlotFeatures);
    float f[kSlotFeatures] = {};
    const bool wait = v == u;
    const int k = wait ? 1 : g.Steps(u, v);
    const int dv = std::min(dg[v], kUnreachable);
    const int extra = wait ? 1 : k + dv - du;
    f[0] = 1.0f;
    f[1] = Clamp(extra / max_edge_, 3.0);
    f[2] = !wait && extra == 0 ? 1.0f : 0.0f;
    f[3] = Clamp(k / max_edge_, 1.0);
    f[4] = Clamp(dv / dist_norm_, 2.0);
    if (!wait && Marked(v)) {
      const DroneId j = at_[v];
      const DroneState& o = obs.drones[j];
      f[5] = o.Active() ? 1.0f : 0.0f;
      f[6] = o.Active() ? 0.0f : 1.0f;
      const NodeId pj = static_cast<size_t>(j) < predicted.size() ? predicted[j] : kNoNode;
      f[7] = !o.Active() || pj == v ? 1.0f : 0.0f;
      f[8] = o.Active() && pj == u ? 1.0f : 0.0f;
    }
    if (inbound_stamp_[v] == stamp_) {
      f[9] = Clamp(inbound_[v] / 2.0, 1.0);
      f[10] = 1.0f - Clamp(soonest_[v] / max_edge_, 1.0);
    }
    if (!wait) {
      f[11] = std::find(heading_to_me_.begin(), heading_to_me_.end(), v) != heading_to_me_.end()
                  ? 1.0f
                  : 0.0f;
    }
    if (into_stamp_[v] == stamp_) {
      const int others = into_[v] - (hinted == v && !wait ? 1 : 0);
      f[12] = Clamp(others / 2.0, 1.0);
    }
    // Congestion ahead: the next nodes of a shortest path from v to the target, held or flown to.
    int held = 0;
    NodeId x = v;
    for (int step = 0; step < kAheadNodes && x != me.goal; ++step) {
      x = paths_->NextHop(x, me.goal);
      if (x == kNoNode) break;
      if ((Marked(x) && x != u) || inbound_stamp_[x] == stamp_) ++held;
    }
    f[13] = static_cast<float>(held) / kAheadNodes;
    const Ball b = CountAround(v, u);
    f[14] = Clamp(static_cast<double>(b.busy) / b.nodes, 1.0);
    f[15] = Clamp(static_cast<double>(b.idle) / b.nodes, 1.0);
    for (int i = 0; i < kSlotFeatures; ++i) {
      if (f[i] != 0.0f) tau->Add(base + static_cast<uint32_t>(i), f[i]);
    }
  }
  const uint32_t base = static_cast<uint32_t>(slots_ + slots_ * kSlotFeatures);
  float f[kGlobalFeatures] = {};
  f[0] = order.after_target != kNoNode ? 1.0f : 0.0f;
  f[1] = order.after_target == kNoNode ? 1.0f : 0.0f;
  f[2] = Clamp(du / dist_norm_, 2.0);
  f[3] = Clamp(order.waited / 50.0, 3.0);
  if (order.after_target != kNoNode) {
    f[4] = Clamp(std::min(paths_->Distance(me.goal, order.after_target), kUnreachable) / dist_norm_,
                 2.0);
  }
  const Ball b = CountAround(u, u);
  f[5] = Clamp(static_cast<double>(b.busy) / b.nodes, 1.0);
  f[6] = Clamp(static_cast<double>(b.idle) / b.nodes, 1.0);
  f[7] = 1.0f;
  for (int i = 0; i < kGlobalFeatures; ++i) {
    if (f[i] != 0.0f) tau->Add(base + static_cast<uint32_t>(i), f[i]);
  }
}

}  // namespace skylane
