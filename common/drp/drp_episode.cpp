#include "common/drp/drp_episode.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "common/drp/python_round.h"

namespace skylane {
namespace {

double Distance(double ax, double ay, double bx, double by) { return DrpDistance(ax, ay, bx, by); }

// Coordinates are compared bit for bit (the reference compares str() of them: -0.0 != 0.0).
bool SameBits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

uint64_t CoordinateHash(double x, double y) {
  const uint64_t a = std::bit_cast<uint64_t>(x);
  const uint64_t b = std::bit_cast<uint64_t>(y);
  uint64_t h = a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full;
  return h ^ (h >> 29);
}

}  // namespace

bool DrpMove(double x, double y, double tx, double ty, double speed, double* nx, double* ny) {
  const double dist = DrpDistance(x, y, tx, ty);
  if (dist <= speed) {
    *nx = tx;
    *ny = ty;
    return true;
  }
  // The reference: x1 = round(x1 + speed * dx / dist, 2), then round(x1, 2) again, on numpy
  // float64 values. The second rounding changes nothing below 2^51 / 100 (r = k / 100 rounded,
  // r * 100 is within |k| 2^-53 < 1/4 of the integer k), so it is only applied beyond.
  constexpr double kIdempotent = 2.0e13;
  *nx = NumpyRound2(x + speed * (tx - x) / dist);
  *ny = NumpyRound2(y + speed * (ty - y) / dist);
  if (!(std::fabs(*nx) < kIdempotent)) *nx = NumpyRound2(*nx);
  if (!(std::fabs(*ny) < kIdempotent)) *ny = NumpyRound2(*ny);
  return false;
}

const char* ToString(DrpCollision c) {
  return c == DrpCollision::kTerminated ? "terminated" : "bounceback";
}

DrpCollision ParseDrpCollision(const std::string& text) {
  if (text == "terminated") return DrpCollision::kTerminated;
  if (text == "bounceback") return DrpCollision::kBounceback;
  throw std::invalid_argument("unknown DRP collision mode '" + text +
                              "' (expected terminated or bounceback)");
}

const char* ToString(DrpOutcome o) {
  switch (o) {
    case DrpOutcome::kRunning:
      return "running";
    case DrpOutcome::kGoal:
      return "goal";
    case DrpOutcome::kCollision:
      return "collision";
    case DrpOutcome::kTimeup:
      return "timeup";
  }
  return "?";
}

DrpEpisode::DrpEpisode(std::shared_ptr<const Graph> graph, DrpConfig config)
    : graph_(std::move(graph)), config_(config) {
  if (!graph_) throw std::invalid_argument("DrpEpisode needs a graph");
  if (!(config_.speed > 0) || !std::isfinite(config_.speed)) {
    throw std::invalid_argument("DRP speed must be > 0, got " + std::to_string(config_.speed));
  }
  if (config_.time_limit <= 0) {
    throw std::invalid_argument("DRP time_limit must be > 0, got " +
                                std::to_string(config_.time_limit));
  }
  const int n = graph_->NumNodes();
  size_t size = 8;
  while (size < 4 * static_cast<size_t>(n)) size *= 2;
  table_.assign(size, kNoNode);
  table_mask_ = size - 1;
  canonical_.resize(n);
  for (NodeId v = 0; v < n; ++v) {
    const Node& p = graph_->node(v);
    const NodeId same = NodeAt(p.x, p.y);
    if (same != kNoNode) {
      canonical_[v] = same;  // an earlier node has these coordinates: it wins
      continue;
    }
    canonical_[v] = v;
    uint64_t slot = CoordinateHash(p.x, p.y) & table_mask_;
    while (table_[slot] != kNoNode) slot = (slot + 1) & table_mask_;
    table_[slot] = v;
  }
}

NodeId DrpEpisode::NodeAt(double x, double y) const {
  uint64_t slot = CoordinateHash(x, y) & table_mask_;
  while (true) {
    const NodeId v = table_[slot];
    if (v == kNoNode) return kNoNode;
    const Node& p = graph_->node(v);
    if (SameBits(p.x, x) && SameBits(p.y, y)) return v;
    slot = (slot + 1) & table_mask_;
  }
}

void DrpEpisode::Reset(const std::vector<NodeId>& starts, const std::vector<NodeId>& goals) {
  if (starts.size() != goals.size()) {
    throw std::invalid_argument("DRP task has " + std::to_string(starts.size()) + " starts but " +
                                std::to_string(goals.size()) + " goals");
  }
  const int n = static_cast<int>(starts.size());
  for (int i = 0; i < n; ++i) {
    for (NodeId v : {starts[i], goals[i]}) {
      if (!graph_->ValidNode(v)) {
        throw std::invalid_argument("DRP task: drone " + std::to_string(i) + ": node " +
                                    std::to_string(v) + " is not a node of the map (" +
                                    std::to_string(graph_->NumNodes()) + " nodes)");
      }
    }
  }
  drones_.assign(n, DrpDrone{});
  for (int i = 0; i < n; ++i) {
    DrpDrone& d = drones_[i];
    const Node& p = graph_->node(starts[i]);
    d.x = p.x;
    d.y = p.y;
    d.at = canonical_[starts[i]];
    d.start = d.target = starts[i];
    d.current_goal = kNoNode;
    d.goal = goals[i];
    d.hot_node[0] = starts[i];
    d.hot_value[0] = 1.0;
  }
  rewards_.assign(n, 0.0);
  reward_kinds_.assign(n, DrpRewardKind::kWait);
  new_x_.assign(n, 0.0);
  new_y_.assign(n, 0.0);
  dist_.assign(n, 0.0);
  moving_to_.assign(n, kNoNode);
  arrives_.assign(n, 0);
  step_ = 0;
  reached_count_ = 0;
  collision_steps_ = 0;
  collided_ = timeup_ = goal_ = false;
  done_ = n == 0;
}

// The reference's get_avail_action_fun: [goal] when the point == the goal's coordinates (a
// numeric ==), else the node's neighbours and itself when the point is a node's (str()), else
// [current_goal].
bool DrpEpisode::Pinned(DroneId i) const {
  const DrpDrone& d = drones_[i];
  const Node& g = graph_->node(d.goal);
  return d.x == g.x && d.y == g.y;
}

bool DrpEpisode::IsAvailable(DroneId i, NodeId a) const {
  const DrpDrone& d = drones_[i];
  if (Pinned(i)) return a == d.goal;
  if (d.at == kNoNode) return a == d.current_goal && a != kNoNode;
  return a == d.at || graph_->Adjacent(d.at, a);
}

void DrpEpisode::AvailActions(DroneId i, std::vector<NodeId>* out) const {
  out->clear();
  const DrpDrone& d = drones_[i];
  if (Pinned(i)) {
    out->push_back(d.goal);
  } else if (d.at == kNoNode) {
    if (d.current_goal != kNoNode) out->push_back(d.current_goal);
  } else {
    out->push_back(d.at);
    for (const Neighbor& nb : graph_->Neighbors(d.at)) out->push_back(nb.node);
  }
}

void DrpEpisode::Step(const NodeId* actions) {
  if (done_) throw std::logic_error("DrpEpisode::Step called after the episode ended; call Reset");
  const int n = NumDrones();
  const double speed = config_.speed;
  ++step_;

  // 1. Tentative moves (the reference's step, part 1). A drone waits on an unavailable action and
  // on an action whose coordinates are its point (its own node; its goal when pinned).
  for (int i = 0; i < n; ++i) {
    DrpDrone& d = drones_[i];
    const NodeId a = actions[i];
    new_x_[i] = d.x;
    new_y_[i] = d.y;
    moving_to_[i] = kNoNode;
    bool moves = graph_->ValidNode(a) && IsAvailable(i, a);
    if (moves) {
      const Node& g = graph_->node(a);
      moves = !(g.x == d.x && g.y == d.y);
    }
    if (!moves) {
      d.wait += 1.0;
      continue;
    }
    const Node& g = graph_->node(a);
    const double dist = Distance(d.x, d.y, g.x, g.y);
    moving_to_[i] = a;
    dist_[i] = dist;
    arrives_[i] = DrpMove(d.x, d.y, g.x, g.y, speed, &new_x_[i], &new_y_[i]) ? 1 : 0;
    d.distance += arrives_[i] ? dist : speed;
  }

  // 2. Collision: any two tentative points closer than 5 (math.dist).
  collided_ = false;
  for (int i = 0; i < n && !collided_; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (DrpCollide(new_x_[i], new_y_[i], new_x_[j], new_y_[j])) {
        collided_ = true;
        break;
      }
    }
  }

  const DrpRewards& r = config_.rewards;
  if (collided_) {
    ++collision_steps_;
    const bool end = config_.collision == DrpCollision::kTerminated;
    for (int i = 0; i < n; ++i) {
      rewards_[i] = r.collision * speed;
      reward_kinds_[i] = DrpRewardKind::kCollision;
      drones_[i].done = end;
    }
  } else {
    // 3. Apply the moves (the reference's state and one-hot writes), then the rewards.
    for (int i = 0; i < n; ++i) {
      DrpDrone& d = drones_[i];
      const NodeId a = moving_to_[i];
      const double old_x = d.x, old_y = d.y;
      if (a != kNoNode) {
        d.target = d.current_goal = a;
        if (arrives_[i]) {
          d.hot_node[0] = a;
          d.hot_value[0] = 1.0;
          d.hot_node[1] = kNoNode;
          d.start = d.target = a;
          d.current_goal = kNoNode;
        } else {
          const Node& sp = graph_->node(d.start);
          const double ds = Distance(sp.x, sp.y, new_x_[i], new_y_[i]);
          const double rate = NumpyRound2(ds / (ds + dist_[i]));
          d.hot_node[0] = a;
          d.hot_value[0] = rate;
          if (d.start == a) {  // turning back: the second write lands on the same entry
            d.hot_value[0] = 1.0 - rate;
            d.hot_node[1] = kNoNode;
          } else {
            d.hot_node[1] = d.start;
            d.hot_value[1] = 1.0 - rate;
          }
        }
        d.x = new_x_[i];
        d.y = new_y_[i];
        d.at = arrives_[i] ? canonical_[a] : NodeAt(d.x, d.y);
      }
      // The reference's reward(): at its goal (str() of the point), first time there when the
      // point changed, else parked; elsewhere a wait when the point did not change, else a move.
      const Node& g = graph_->node(d.goal);
      const bool moved = !(d.x == old_x && d.y == old_y);
      if (SameBits(d.x, g.x) && SameBits(d.y, g.y)) {
        if (moved) {
          rewards_[i] = r.goal;
          reward_kinds_[i] = DrpRewardKind::kGoal;
          d.done = true;
          if (!d.reached) {
            d.reached = true;
            d.arrival_step = step_;
            ++reached_count_;
          }
        } else {
          rewards_[i] = 0.0;
          reward_kinds_[i] = DrpRewardKind::kParked;
        }
      } else {
        rewards_[i] = moved ? r.move * speed : r.wait * speed;
        reward_kinds_[i] = moved ? DrpRewardKind::kMove : DrpRewardKind::kWait;
      }
    }
  }

  // info["goal"]: every flag set by the moves themselves, before the step limit sets them all.
  goal_ = !collided_ &&
          std::all_of(drones_.begin(), drones_.end(), [](const DrpDrone& d) { return d.done; });
  timeup_ = step_ >= config_.time_limit;
  if (timeup_) {
    for (auto& d : drones_) d.done = true;
  }
  done_ = std::all_of(drones_.begin(), drones_.end(), [](const DrpDrone& d) { return d.done; });
}

DrpOutcome DrpEpisode::outcome() const {
  if (!done_) return DrpOutcome::kRunning;
  if (goal_) return DrpOutcome::kGoal;
  if (collided_) return DrpOutcome::kCollision;
  return DrpOutcome::kTimeup;
}

int DrpEpisode::PositionEntries(DroneId i, NodeId node[2], double value[2]) const {
  const DrpDrone& d = drones_[i];
  int k = 0;
  for (int s = 0; s < 2; ++s) {
    if (d.hot_node[s] == kNoNode || d.hot_value[s] == 0.0) continue;
    node[k] = d.hot_node[s];
    value[k] = d.hot_value[s];
    ++k;
  }
  if (k == 2 && node[0] > node[1]) {
    std::swap(node[0], node[1]);
    std::swap(value[0], value[1]);
  }
  return k;
}

// The reference's neighbor_filter_obs + calc_neighbor_filter, on the one-hot positions: a drone
// with one non-zero entry is type "n" at it and adds N times its entry to `state`, any other is
// type "e" and adds its entries; `heading[v]` counts the type-"e" drones whose current_goal is v.
void DrpEpisode::Observation(DroneId i, std::vector<double>* out) const {
  const int nv = graph_->NumNodes();
  const int n = NumDrones();
  const double big = static_cast<double>(n);
  std::vector<double> state(nv, 0.0);
  std::vector<int> heading(nv, 0);
  NodeId node[2];
  double value[2];
  for (int j = 0; j < n; ++j) {
    const int k = PositionEntries(j, node, value);
    if (k == 1) {
      state[node[0]] += value[0] * big;
      continue;
    }
    for (int s = 0; s < k; ++s) state[node[s]] += value[s];
    const NodeId cg = drones_[j].current_goal;
    if (cg != kNoNode) ++heading[cg];
  }
  out->assign(2 * nv, 0.0);
  const DrpDrone& d = drones_[i];
  for (int s = 0; s < 2; ++s) {
    if (d.hot_node[s] != kNoNode) (*out)[d.hot_node[s]] = d.hot_value[s];
  }
  const int k = PositionEntries(i, node, value);
  if (k == 1) {
    const NodeId u = node[0];
    for (const Neighbor& nb : graph_->Neighbors(u)) {
      const NodeId v = nb.node;
      if (state[v] >= big || (state[v] > 0 && state[u] > big) || (state[v] > 0 && heading[v] > 0)) {
        (*out)[v] = -1.0;
      }
    }
  } else if (d.current_goal != kNoNode) {
    const NodeId g = d.current_goal;
    if (state[g] > big || (state[g] > 0 && heading[g] - 1 > 0)) (*out)[g] = -1.0;
  }
  (*out)[nv + d.goal] = 1.0;
}

DrpPlace DrpEpisode::Place(DroneId i) const {
  const DrpDrone& d = drones_[i];
  DrpPlace p;
  NodeId node[2];
  double value[2];
  const int k = PositionEntries(i, node, value);
  if (k == 1) {
    p.node = node[0];
    return p;
  }
  p.on_edge = true;
  p.edge_a = k == 2 ? node[0] : kNoNode;
  p.edge_b = k == 2 ? node[1] : kNoNode;
  p.current_start = d.start;
  p.current_goal = d.current_goal;
  return p;
}

}  // namespace skylane
