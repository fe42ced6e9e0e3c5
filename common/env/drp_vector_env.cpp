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
      pool_(std::max(1, config_.num_threads), config_.spin_us) {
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
  batch_size_ = config_.batch_size <= 0 ? n : std::min(config_.batch_size, n);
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

int DrpVectorEnv::in_flight() const {
  std::lock_guard<std::mutex> lock(done_mutex_);
  return in_flight_ + static_cast<int>(finished_.size());
}

void DrpVectorEnv::WaitIdle() {
  std::unique_lock<std::mutex> lock(done_mutex_);
  done_cv_.wait(lock, [this] { return in_flight_ == 0; });
  for (int32_t env : finished_) worlds_[env].busy = false;
  finished_.clear();
  finished_count_.store(0, std::memory_order_release);
}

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
  pool_.ParallelFor(num_envs(), [this](int i) { ResetWorld(i); });
}

void DrpVectorEnv::Step(const int32_t* actions) {
  WaitIdle();
  for (int i = 0; i < num_envs(); ++i) {
    LoadActions(i, actions + static_cast<size_t>(i) * num_drones_);
  }
  // As VectorEnv::Step: a batch the caller steps faster alone than a hand-off costs runs
  // serially, timed again every 256 steps; results do not depend on it.
  const double min_us = config_.parallel_min_us;
  const bool measure =
      pool_.size() > 1 && min_us > 0.0 && (serial_batch_us_ < 0.0 || steps_ % 256 == 0);
  ++steps_;
  if (pool_.size() <= 1 || measure || (serial_batch_us_ >= 0.0 && serial_batch_us_ < min_us)) {
    const auto t0 = std::chrono::steady_clock::now();
    std::exception_ptr error;
    for (int i = 0; i < num_envs(); ++i) {
      try {
        StepWorld(i);
      } catch (...) {
        if (!error) error = std::current_exception();
      }
    }
    if (error) std::rethrow_exception(error);
    if (pool_.size() > 1 && (measure || steps_ % 64 == 0)) {
      serial_batch_us_ =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    }
    return;
  }
  pool_.ParallelFor(num_envs(), [this](int i) { StepWorld(i); });
}

void DrpVectorEnv::Send(const int32_t* actions, const int32_t* env_ids, int count) {
  {
    std::lock_guard<std::mutex> lock(done_mutex_);
    for (int r = 0; r < count; ++r) {
      const int32_t env = env_ids[r];
      if (env < 0 || env >= num_envs()) {
        throw std::invalid_argument("DrpVectorEnv.send: env id " + std::to_string(env) +
                                    " outside 0.." + std::to_string(num_envs() - 1));
      }
      if (worlds_[env].busy) {
        throw std::invalid_argument("DrpVectorEnv.send: world " + std::to_string(env) +
                                    " was sent and not received yet");
      }
      for (int q = 0; q < r; ++q) {
        if (env_ids[q] == env) {
          throw std::invalid_argument("DrpVectorEnv.send: world " + std::to_string(env) +
                                      " twice in one call");
        }
      }
    }
    for (int r = 0; r < count; ++r) worlds_[env_ids[r]].busy = true;
    in_flight_ += count;
  }
  for (int r = 0; r < count; ++r) {
    LoadActions(env_ids[r], actions + static_cast<size_t>(r) * num_drones_);
  }
  const int slices = std::max(1, std::min(pool_.size(), count));
  std::vector<std::function<void()>> jobs;
  jobs.reserve(slices);
  for (int k = 0; k < slices; ++k) {
    std::vector<int> slice(env_ids + static_cast<int64_t>(count) * k / slices,
                           env_ids + static_cast<int64_t>(count) * (k + 1) / slices);
    jobs.push_back([this, slice = std::move(slice)] {
      for (int env : slice) StepWorld(env);
      bool wake = false;
      {
        std::lock_guard<std::mutex> lock(done_mutex_);
        finished_.insert(finished_.end(), slice.begin(), slice.end());
        finished_count_.store(static_cast<int>(finished_.size()), std::memory_order_release);
        in_flight_ -= static_cast<int>(slice.size());
        wake = static_cast<int>(finished_.size()) >= recv_want_ || in_flight_ == 0;
      }
      if (wake) done_cv_.notify_all();
    });
  }
  pool_.SubmitMany(std::move(jobs));
}

std::vector<int32_t> DrpVectorEnv::Recv() {
  std::unique_lock<std::mutex> lock(done_mutex_);
  const int outstanding = in_flight_ + static_cast<int>(finished_.size());
  if (outstanding == 0) throw std::logic_error("DrpVectorEnv.recv: no world was sent");
  const int want = std::min(batch_size_, outstanding);
  if (static_cast<int>(finished_.size()) < want && config_.spin_us > 0) {
    lock.unlock();
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::microseconds(config_.spin_us);
    while (finished_count_.load(std::memory_order_acquire) < want &&
           std::chrono::steady_clock::now() < until) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
    lock.lock();
  }
  recv_want_ = want;
  done_cv_.wait(lock, [&] { return static_cast<int>(finished_.size()) >= want; });
  recv_want_ = 1;
  std::vector<int32_t> ids(finished_.begin(), finished_.begin() + want);
  finished_.erase(finished_.begin(), finished_.begin() + want);
  finished_count_.store(static_cast<int>(finished_.size()), std::memory_order_release);
  for (int32_t env : ids) worlds_[env].busy = false;
  return ids;
}

}  // namespace skylane
