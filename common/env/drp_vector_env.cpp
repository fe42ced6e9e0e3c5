#include "common/env/drp_vector_env.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

namespace skylane {

NodeId DrpTaskDraw::Choice(std::vector<NodeId>* nodes) {
  const uint32_t rng = static_cast<uint32_t>(nodes->size() - 1);
  uint32_t k = 0;
  if (rng > 0) {
    uint32_t mask = rng;
    for (int s = 1; s < 32; s *= 2) mask |= mask >> s;
    do {
      k = static_cast<uint32_t>(mt_()) & mask;
    } while (k > rng);
  }
  const NodeId v = (*nodes)[k];
  nodes->erase(nodes->begin() + k);
  return v;
}

void DrpTaskDraw::Draw(int num_nodes, int num_drones, const std::vector<NodeId>& fixed_starts,
                       const std::vector<NodeId>& fixed_goals, std::vector<NodeId>* starts,
                       std::vector<NodeId>* goals) {
  std::vector<NodeId> nodes(num_nodes);
  for (int v = 0; v < num_nodes; ++v) nodes[v] = v;
  if (fixed_starts.empty()) {
    starts->clear();
    for (int i = 0; i < num_drones; ++i) starts->push_back(Choice(&nodes));
  } else {
    *starts = fixed_starts;
    std::erase_if(nodes, [&](NodeId v) {
      return std::find(starts->begin(), starts->end(), v) != starts->end();
    });
  }
  if (fixed_goals.empty()) {
    goals->clear();
    for (int i = 0; i < num_drones; ++i) goals->push_back(Choice(&nodes));
  } else {
    *goals = fixed_goals;
  }
}

DrpVectorEnv::DrpVectorEnv(std::shared_ptr<const Graph> graph, DrpVectorEnvConfig config)
    : graph_(std::move(graph)),
      config_(std::move(config)),
      batch_(WorldBatchConfig{config_.num_threads, config_.spin_us, config_.parallel_min_us, {}},
             "DrpVectorEnv") {
  const std::string where = "DrpVectorEnv (common/env/drp_vector_env.cpp): ";
  if (!graph_) throw std::invalid_argument(where + "no map");
  const int n = config_.num_envs;
  if (n < 1) throw std::invalid_argument(where + "num_envs " + std::to_string(n) + " < 1");
  num_nodes_ = graph_->NumNodes();
  num_drones_ = config_.num_drones;
  if (num_drones_ < 1 || num_drones_ > num_nodes_) {
    throw std::invalid_argument(where + "drones " + std::to_string(num_drones_) + " outside 1.." +
                                std::to_string(num_nodes_));
  }
  for (const auto* lists : {&config_.starts, &config_.goals}) {
    const char* what = lists == &config_.starts ? "starts" : "goals";
    if (lists->size() > 1 && static_cast<int>(lists->size()) != n) {
      throw std::invalid_argument(where + what + " has " + std::to_string(lists->size()) +
                                  " lists for " + std::to_string(n) + " worlds");
    }
    for (const auto& list : *lists) {
      if (!list.empty() && static_cast<int>(list.size()) != num_drones_) {
        throw std::invalid_argument(where + what + " has " + std::to_string(list.size()) +
                                    " nodes for " + std::to_string(num_drones_) + " drones");
      }
      for (NodeId v : list) {
        if (!graph_->ValidNode(v)) {
          throw std::invalid_argument(where + what + ": node " + std::to_string(v) +
                                      " is not a node of the map (0.." +
                                      std::to_string(num_nodes_ - 1) + ")");
        }
      }
    }
  }
  if (!config_.avail_order.empty() && static_cast<int>(config_.avail_order.size()) != num_nodes_) {
    throw std::invalid_argument(where + "avail_order has " +
                                std::to_string(config_.avail_order.size()) + " lists for " +
                                std::to_string(num_nodes_) + " nodes");
  }
  max_legal_ = 1 + graph_->MaxDegree();
  batch_.Resize(n, config_.batch_size);
  worlds_.reserve(n);
  for (int i = 0; i < n; ++i) worlds_.emplace_back(graph_, config_.drp);
  const size_t slots = static_cast<size_t>(n) * num_drones_;
  rows_.obs.assign(slots * obs_size(), 0.0);
  rows_.mask.assign(slots * num_nodes_, 0);
  rows_.legal.assign(slots * max_legal_, -1);
  rows_.num_legal.assign(slots, 0);
  rows_.reward.assign(slots, 0.0);
  rows_.drone_done.assign(slots, 0);
  rows_.wait.assign(slots, 0.0);
  rows_.distance.assign(slots, 0.0);
  rows_.starts.assign(slots, -1);
  rows_.goals.assign(slots, -1);
  for (auto* v : {&rows_.goal, &rows_.collision, &rows_.timeup, &rows_.done, &rows_.first}) {
    v->assign(n, 0);
  }
  rows_.step.assign(n, 0);
  rows_.episode.assign(n, 0);
  rows_.outcome.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    worlds_[i].draw.Seed(config_.seed + static_cast<uint32_t>(i));
    DrawFirst(i);
  }
}

DrpVectorEnv::~DrpVectorEnv() { WaitIdle(); }

int DrpVectorEnv::in_flight() const { return batch_.outstanding(); }

void DrpVectorEnv::WaitIdle() { batch_.WaitIdle(); }

namespace {
const std::vector<NodeId>& TaskOf(const std::vector<std::vector<NodeId>>& lists, int env) {
  static const std::vector<NodeId> kNone;
  if (lists.empty()) return kNone;
  return lists.size() == 1 ? lists[0] : lists[env];
}
}  // namespace

void DrpVectorEnv::DrawFirst(int env) {
  Slot& s = worlds_[env];
  s.draw.Draw(num_nodes_, num_drones_, TaskOf(config_.starts, env), TaskOf(config_.goals, env),
              &s.starts, &s.goals);
  s.episode_index = -1;
}

void DrpVectorEnv::ResetWorld(int env) {
  Slot& s = worlds_[env];
  s.draw.Draw(num_nodes_, num_drones_, TaskOf(config_.starts, env), TaskOf(config_.goals, env),
              &s.starts, &s.goals);
  s.episode.Reset(s.starts, s.goals);
  ++s.episode_index;
  s.needs_reset = s.episode.done();
  WriteRow(env, true);
}

void DrpVectorEnv::StepWorld(int env) {
  Slot& s = worlds_[env];
  if (s.needs_reset) {
    ResetWorld(env);
    return;
  }
  s.episode.Step(s.actions.data());
  s.needs_reset = s.episode.done();
  WriteRow(env, false);
}

void DrpVectorEnv::WriteRow(int env, bool first) {
  Slot& s = worlds_[env];
  const DrpEpisode& e = s.episode;
  const int nd = num_drones_;
  const int nv = num_nodes_;
  const size_t base = static_cast<size_t>(env) * nd;
  const auto& drones = e.drones();
  for (int d = 0; d < nd; ++d) {
    const size_t slot = base + d;
    e.Observation(d, &s.obs);
    std::memcpy(rows_.obs.data() + slot * obs_size(), s.obs.data(), sizeof(double) * obs_size());
    uint8_t* mask = rows_.mask.data() + slot * nv;
    int32_t* legal = rows_.legal.data() + slot * max_legal_;
    std::memset(mask, 0, nv);
    std::fill(legal, legal + max_legal_, -1);
    // The core decides what is available; at a node (not pinned) it is listed in avail_order.
    const DrpDrone& dr = drones[d];
    const std::vector<NodeId>* list = &s.scratch;
    if (!config_.avail_order.empty() && !e.Pinned(d) && dr.at != kNoNode) {
      list = &config_.avail_order[dr.at];
    } else {
      e.AvailActions(d, &s.scratch);
    }
    const int k = std::min(static_cast<int>(list->size()), max_legal_);
    for (int j = 0; j < k; ++j) {
      legal[j] = (*list)[j];
      mask[(*list)[j]] = 1;
    }
    rows_.num_legal[slot] = k;
    rows_.reward[slot] = first ? 0.0 : e.rewards()[d];
    rows_.drone_done[slot] = dr.done ? 1 : 0;
    rows_.wait[slot] = dr.wait;
    rows_.distance[slot] = dr.distance;
    rows_.starts[slot] = s.starts[d];
    rows_.goals[slot] = s.goals[d];
  }
  rows_.goal[env] = e.goal() ? 1 : 0;
  rows_.collision[env] = e.collided() ? 1 : 0;
  rows_.timeup[env] = e.timeup() ? 1 : 0;
  rows_.step[env] = e.step();
  rows_.done[env] = e.done() ? 1 : 0;
  rows_.first[env] = first ? 1 : 0;
  rows_.episode[env] = s.episode_index;
  rows_.outcome[env] = static_cast<int8_t>(e.outcome());
}

void DrpVectorEnv::LoadActions(int env, const int32_t* row) {
  Slot& s = worlds_[env];
  s.actions.resize(num_drones_);
  for (int d = 0; d < num_drones_; ++d) {
    s.actions[d] = row[d] >= 0 && row[d] < num_nodes_ ? row[d] : kNoNode;
  }
}

void DrpVectorEnv::Reset(std::optional<uint32_t> seed) {
  WaitIdle();
  if (seed) {
    for (int i = 0; i < num_envs(); ++i) {
      worlds_[i].draw.Seed(*seed + static_cast<uint32_t>(i));
      DrawFirst(i);
    }
  }
  batch_.ParallelFor(num_envs(), [this](int i) { ResetWorld(i); });
}

void DrpVectorEnv::Step(const int32_t* actions) {
  WaitIdle();
  for (int i = 0; i < num_envs(); ++i) {
    LoadActions(i, actions + static_cast<size_t>(i) * num_drones_);
  }
  batch_.StepAll([this](int i) { StepWorld(i); });
}

void DrpVectorEnv::Send(const int32_t* actions, const int32_t* env_ids, int count) {
  batch_.Send(
      env_ids, count,
      [this, actions](int r, int env) {
        LoadActions(env, actions + static_cast<size_t>(r) * num_drones_);
      },
      [this](int env) { StepWorld(env); });
}

std::vector<int32_t> DrpVectorEnv::Recv() { return batch_.Recv(); }

}  // namespace skylane
