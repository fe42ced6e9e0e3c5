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

uint64_t CoordinateHash(double x, double y) {
  // +0.0 folds -0.0 into 0.0: equal coordinates must hash alike.
  const uint64_t a = std::bit_cast<uint64_t>(x + 0.0);
  const uint64_t b = std::bit_cast<uint64_t>(y + 0.0);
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
  *nx = PythonRound2(x + speed * (tx - x) / dist);
  *ny = PythonRound2(y + speed * (ty - y) / dist);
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
    if (p.x == x && p.y == y) return v;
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
    d.goal = goals[i];
    d.obs_at = true;
    d.obs_s = starts[i];
  }
  rewards_.assign(n, 0.0);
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

bool DrpEpisode::Pinned(DroneId i) const {
  const DrpDrone& d = drones_[i];
  return d.reached || (d.at != kNoNode && d.at == canonical_[d.goal]);
}

bool DrpEpisode::IsAvailable(DroneId i, NodeId a) const {
  const DrpDrone& d = drones_[i];
  if (Pinned(i)) return a == d.goal;
  if (d.at == kNoNode) return a == d.target;
  return a == d.at || graph_->Adjacent(d.at, a);
}

void DrpEpisode::AvailActions(DroneId i, std::vector<NodeId>* out) const {
  out->clear();
  const DrpDrone& d = drones_[i];
  if (Pinned(i)) {
    out->push_back(d.goal);
  } else if (d.at == kNoNode) {
    out->push_back(d.target);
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

  // 1. Tentative moves. A drone waits on an unavailable action, on its own node, and when parked.
  for (int i = 0; i < n; ++i) {
    DrpDrone& d = drones_[i];
    const NodeId a = actions[i];
    new_x_[i] = d.x;
    new_y_[i] = d.y;
    moving_to_[i] = kNoNode;
    bool moves;
    if (Pinned(i)) {
      moves = false;
    } else if (d.at == kNoNode) {
      moves = a == d.target;
    } else {
      moves = a != d.at && graph_->ValidNode(a) && graph_->Adjacent(d.at, a);
    }
    if (!moves) {
      d.wait += 1.0;
      continue;
    }
    const Node& g = graph_->node(a);
    const double dist = Distance(d.x, d.y, g.x, g.y);
    moving_to_[i] = a;
    dist_[i] = dist;
    if (dist <= speed) {
      new_x_[i] = g.x;
      new_y_[i] = g.y;
      arrives_[i] = 1;
      d.distance += dist;
    } else {
      new_x_[i] = PythonRound2(d.x + speed * (g.x - d.x) / dist);
      new_y_[i] = PythonRound2(d.y + speed * (g.y - d.y) / dist);
      arrives_[i] = 0;
      d.distance += speed;
    }
  }

  // 2. Collision: any two tentative points closer than the speed.
  // sqrt is monotonic, so only squared distances within a hair of speed^2 need the exact test.
  collided_ = false;
  const double near_low = speed * speed * (1 - 1e-9), near_high = speed * speed * (1 + 1e-9);
  for (int i = 0; i < n && !collided_; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double dx = new_x_[i] - new_x_[j], dy = new_y_[i] - new_y_[j];
      const double s = dx * dx + dy * dy;
      if (s < near_low || (s <= near_high && std::sqrt(s) < speed)) {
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
      drones_[i].done = end;
    }
  } else {
    // 3. Apply the moves, then arrivals.
    for (int i = 0; i < n; ++i) {
      DrpDrone& d = drones_[i];
      const NodeId a = moving_to_[i];
      if (d.reached) {
        rewards_[i] = 0.0;
        continue;
      }
      if (a == kNoNode) {
        rewards_[i] = r.wait * speed;
        continue;
      }
      rewards_[i] = r.move * speed;
      if (arrives_[i]) {
        d.obs_at = true;
        d.obs_s = a;
        d.start = d.target = a;
        d.at = canonical_[a];
      } else {
        const NodeId s = d.start;
        const Node& sp = graph_->node(s);
        d.obs_at = false;
        d.obs_s = s;
        d.obs_g = a;
        d.obs_ds = Distance(sp.x, sp.y, new_x_[i], new_y_[i]);
        d.obs_dg = dist_[i];
        d.target = a;
        d.at = NodeAt(new_x_[i], new_y_[i]);
      }
      d.x = new_x_[i];
      d.y = new_y_[i];
      if (d.at == d.goal) {
        d.reached = true;
        d.done = true;
        d.arrival_step = step_;
        ++reached_count_;
        rewards_[i] = r.goal;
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

void DrpEpisode::Observation(DroneId i, std::vector<double>* out) const {
  const int nv = graph_->NumNodes();
  const int n = NumDrones();
  const double big = static_cast<double>(n);
  std::vector<double> occ(nv, 0.0);
  std::vector<int> head(nv, 0);
  auto half = [&](const DrpDrone& d, double* h) {
    if (d.obs_at) {
      h[d.obs_s] = 1.0;
      return;
    }
    const double rate = PythonRound2(d.obs_ds / (d.obs_ds + d.obs_dg));
    h[d.obs_s] = 1.0 - rate;
    h[d.obs_g] = rate;
  };
  std::vector<double> tmp(nv);
  for (const DrpDrone& d : drones_) {
    if (d.at != kNoNode) {
      occ[d.at] += big;
      continue;
    }
    std::fill(tmp.begin(), tmp.end(), 0.0);
    half(d, tmp.data());
    for (int v = 0; v < nv; ++v) occ[v] += tmp[v];
    ++head[d.target];
  }
  out->assign(2 * nv, 0.0);
  const DrpDrone& d = drones_[i];
  half(d, out->data());
  if (d.at != kNoNode) {
    const NodeId u = d.at;
    for (const Neighbor& nb : graph_->Neighbors(u)) {
      const NodeId v = nb.node;
      if (occ[v] >= big || (occ[v] > 0 && occ[u] > big) || (occ[v] > 0 && head[v] > 0)) {
        (*out)[v] = -1.0;
      }
    }
  } else {
    const NodeId g = d.target;
    if (occ[g] > big || (occ[g] > 0 && head[g] - 1 > 0)) (*out)[g] = -1.0;
  }
  (*out)[nv + d.goal] = 1.0;
}

DrpPlace DrpEpisode::Place(DroneId i) const {
  const DrpDrone& d = drones_[i];
  DrpPlace p;
  if (d.at != kNoNode) {
    p.node = d.at;
    return p;
  }
  p.on_edge = true;
  p.edge_a = std::min(d.start, d.target);
  p.edge_b = std::max(d.start, d.target);
  p.current_start = d.start;
  p.current_goal = d.target;
  return p;
}

}  // namespace skylane
