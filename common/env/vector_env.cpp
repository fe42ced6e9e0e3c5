#include "common/env/vector_env.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

#include "common/core/rng.h"
#include "common/core/rules.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

namespace {

// World `spec` for episode `episode` (lifelong: the stream seeded MixSeed(seed, episode)).
World MakeWorld(const WorldSpec& spec, const ObservationEncoder& encoder, int episode) {
  if (!spec.lifelong) return World(spec.graph, spec.config);
  LifelongConfig lc = *spec.lifelong;
  lc.stream.seed = MixSeed(spec.seed, static_cast<uint64_t>(std::max(episode, 0)));
  return MakeLifelongWorld(encoder.paths(), spec.config, std::move(lc));
}

}  // namespace

VectorEnv::Slot::Slot(const WorldSpec& s, const ObservationEncoder* e)
    : world(MakeWorld(s, *e, 0)), encoder(e), spec(s) {}

VectorEnv::VectorEnv(std::vector<WorldSpec> worlds, VectorEnvConfig config)
    : batch_(WorldBatchConfig{config.num_threads, config.spin_us, config.parallel_min_us,
                              config.start_thread},
             "VectorEnv") {
  if (worlds.empty()) throw std::invalid_argument("VectorEnv: no worlds");
  for (size_t i = 0; i < worlds.size(); ++i) {
    const WorldSpec& w = worlds[i];
    const std::string where = "VectorEnv: world " + std::to_string(i) + ": ";
    if (!w.graph) throw std::invalid_argument(where + "no map");
    if (w.num_drones < 1 || w.num_drones > w.graph->NumNodes()) {
      throw std::invalid_argument(where + "num_drones " + std::to_string(w.num_drones) +
                                  " outside 1.." + std::to_string(w.graph->NumNodes()));
    }
    max_drones_ = std::max(max_drones_, w.num_drones);
    max_nodes_ = std::max(max_nodes_, w.graph->NumNodes());
    max_legal_ = std::max(max_legal_, 1 + w.graph->MaxDegree());
  }
  // One encoder per distinct map (and world rules), shared by the worlds on it.
  std::vector<std::pair<const Graph*, bool>> keys;
  worlds_.reserve(worlds.size());
  for (WorldSpec& w : worlds) {
    if (w.lifelong) w.config.vanish_at_goal = false;  // lifelong drones stay in the world
    const std::pair<const Graph*, bool> key{w.graph.get(), w.config.vanish_at_goal};
    auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      keys.push_back(key);
      encoders_.push_back(std::make_unique<ObservationEncoder>(
          w.graph, config.observation, max_drones_, w.config.vanish_at_goal));
      it = keys.end() - 1;
    }
    const ObservationEncoder* encoder = encoders_[it - keys.begin()].get();
    if (w.config.max_steps <= 0) w.config.max_steps = DefaultMaxSteps(*encoder->paths());
    worlds_.emplace_back(w, encoder);
    obs_size_ = std::max(obs_size_, encoder->size());
  }
  const int n = num_envs();
  batch_.Resize(n, config.batch_size);
  const size_t slots = static_cast<size_t>(n) * max_drones_;
  rows_.obs.assign(slots * obs_size_, 0.0f);
  rows_.mask.assign(slots * max_nodes_, 0);
  rows_.legal.assign(slots * max_legal_, -1);
  rows_.num_legal.assign(slots, 0);
  rows_.reward.assign(slots, 0.0f);
  rows_.terminated.assign(slots, 0);
  rows_.truncated.assign(slots, 0);
  rows_.active.assign(slots, 0);
  rows_.team_reward.assign(n, 0.0f);
  rows_.done.assign(n, 0);
  rows_.first.assign(n, 0);
  rows_.episode.assign(n, 0);
  rows_.step.assign(n, 0);
  rows_.team_cost.assign(n, 0);
  rows_.arrived.assign(n, 0);
  rows_.collisions.assign(n, 0);
  rows_.num_drones.assign(n, 0);
  rows_.deliveries.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    worlds_[i].episode = -1;  // the first Reset starts episode 0
    worlds_[i].needs_reset = true;
  }
}

VectorEnv::~VectorEnv() = default;

int VectorEnv::in_flight() const { return batch_.queued(); }

void VectorEnv::WaitIdle() { batch_.WaitIdle(); }

void VectorEnv::ResetWorld(int env) {
  Slot& s = worlds_[env];
  ++s.episode;
  if (s.spec.lifelong && s.spec.lifelong->orders.empty()) {
    s.world = MakeWorld(s.spec, *s.encoder, s.episode);  // the episode's own order stream
  }
  s.world.Reset(GenerateTask(s.spec.graph->NumNodes(), s.spec.num_drones, s.spec.seed,
                             static_cast<uint64_t>(s.episode)));
  s.needs_reset = false;
  if (const LifelongRules* rules = LifelongOf(s.world)) s.events = rules->events();
  WriteRow(env, nullptr);
}

void VectorEnv::StepWorld(int env) {
  Slot& s = worlds_[env];
  if (s.needs_reset) {
    ResetWorld(env);
    return;
  }
  const StepResult result = s.world.Step(s.actions);
  s.needs_reset = s.world.done();
  if (const LifelongRules* rules = LifelongOf(s.world)) s.events = rules->events();
  WriteRow(env, &result);
}

void VectorEnv::WriteRow(int env, const StepResult* result) {
  const Slot& s = worlds_[env];
  const World& w = s.world;
  const auto& drones = w.drones();
  const int nd = w.NumDrones();
  const size_t first = static_cast<size_t>(env) * max_drones_;
  s.encoder->WriteEvery(drones, w.step(), rows_.obs.data() + first * obs_size_, obs_size_);
  thread_local std::vector<NodeId> legal;
  for (int d = 0; d < max_drones_; ++d) {
    const size_t slot = first + d;
    float* obs = rows_.obs.data() + slot * obs_size_;
    uint8_t* mask = rows_.mask.data() + slot * max_nodes_;
    int32_t* legal_row = rows_.legal.data() + slot * max_legal_;
    std::fill(legal_row, legal_row + max_legal_, -1);
    std::fill(mask, mask + max_nodes_, 0);
    rows_.num_legal[slot] = 0;
    if (d >= nd) {
      std::fill(obs, obs + obs_size_, 0.0f);
      rows_.reward[slot] = 0.0f;
      rows_.terminated[slot] = 1;
      rows_.truncated[slot] = 0;
      rows_.active[slot] = 0;
      continue;
    }
    const DroneState& ds = drones[d];
    std::fill(obs + s.encoder->size(), obs + obs_size_, 0.0f);
    const bool active = ds.Active() && !w.done();
    if (active) {
      LegalActions(w.graph(), ds, &legal);
      for (size_t k = 0; k < legal.size(); ++k) {
        mask[legal[k]] = 1;
        legal_row[k] = legal[k];
      }
      rows_.num_legal[slot] = static_cast<int32_t>(legal.size());
    }
    rows_.reward[slot] = result ? static_cast<float>(result->rewards[d]) : 0.0f;
    // A lifelong drone without an order is idle, not done: it waits for the next one.
    const bool gone = s.spec.lifelong ? ds.status == DroneStatus::kCrashed : !ds.Active();
    const bool terminated = w.terminated() || gone;
    rows_.terminated[slot] = terminated ? 1 : 0;
    rows_.truncated[slot] = (!terminated && w.truncated()) ? 1 : 0;
    rows_.active[slot] = active ? 1 : 0;
  }
  rows_.team_reward[env] = result ? static_cast<float>(result->team_reward) : 0.0f;
  rows_.done[env] = w.done() ? 1 : 0;
  rows_.first[env] = result ? 0 : 1;
  rows_.episode[env] = s.episode;
  rows_.step[env] = w.step();
  rows_.team_cost[env] = w.team_cost();
  rows_.arrived[env] = w.arrived();
  rows_.collisions[env] = w.total_collisions();
  rows_.num_drones[env] = nd;
  const LifelongRules* rules = s.spec.lifelong ? LifelongOf(w) : nullptr;
  rows_.deliveries[env] = rules ? static_cast<int32_t>(rules->stats().delivered) : 0;
}

void VectorEnv::LoadActions(int env, const int32_t* row) {
  Slot& s = worlds_[env];
  const auto& drones = s.world.drones();
  s.actions.resize(drones.size());
  for (size_t d = 0; d < drones.size(); ++d) {
    s.actions[d] = drones[d].Active() ? row[d] : IdleAction(drones[d]);
  }
}

void VectorEnv::Reset(std::optional<uint64_t> seed) {
  WaitIdle();
  for (int i = 0; i < num_envs(); ++i) {
    if (seed) {
      worlds_[i].spec.seed = *seed + static_cast<uint64_t>(i);
      worlds_[i].episode = -1;
    }
  }
  batch_.ParallelFor(num_envs(), [this](int i) { ResetWorld(i); });
}

void VectorEnv::Step(const int32_t* actions) {
  WaitIdle();
  for (int i = 0; i < num_envs(); ++i)
    LoadActions(i, actions + static_cast<size_t>(i) * max_drones_);
  batch_.StepAll([this](int i) { StepWorld(i); });
}

void VectorEnv::Send(const int32_t* actions, const int32_t* env_ids, int count) {
  batch_.Send(
      env_ids, count,
      [this, actions](int r, int env) {
        LoadActions(env, actions + static_cast<size_t>(r) * max_drones_);
      },
      [this](int env) { StepWorld(env); });
}

std::vector<int32_t> VectorEnv::Recv() { return batch_.Recv(); }

}  // namespace skylane
