// N worlds (any maps, any drone counts) stepped together, with autoreset and async send/recv.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/core/graph.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/env/observation.h"
#include "common/env/thread_pool.h"
#include "common/env/world_batch.h"
#include "common/lifelong/lifelong_rules.h"

namespace skylane {

// One world of a VectorEnv. Episode k of world i has the task GenerateTask(|V|, num_drones,
// seed, k), the same as a server room with that seed and a single in-process world.
// With `lifelong` the world is in lifelong mode (MakeLifelongWorld; docs/LIFELONG.md): the task's
// starts place the drones, config.max_steps is the horizon, and, when no orders are given,
// episode k's order stream is seeded MixSeed(seed, k), as skylane-eval --mode lifelong does.
struct WorldSpec {
  std::shared_ptr<const Graph> graph;
  int num_drones = 3;
  WorldConfig config;  // max_steps <= 0: DefaultMaxSteps of the map
  uint64_t seed = 1;
  std::optional<LifelongConfig> lifelong;  // empty: one-shot episodes
};

struct VectorEnvConfig {
  ObservationMode observation = ObservationMode::kFeatures;
  // Threads that step worlds: Step runs on the caller plus num_threads - 1 workers; Send queues
  // on num_threads workers (at least one).
  int num_threads = 1;
  int batch_size = 0;  // worlds Recv returns; 0 = every world
  int spin_us = 200;   // how long an idle worker (and Recv) spins before it sleeps
  // Step runs a batch on the caller alone when the caller measured it to take less than this
  // (a hand-off to a worker costs microseconds: small batches are faster on one thread, so more
  // threads never make Step slower); 0 = always on every thread. Results do not depend on it.
  double parallel_min_us = 50.0;
  ThreadPool::ThreadStarter start_thread;  // empty = std::thread (tests inject a failing one)
};

// The rows of every world, each array world-major: world i's entries start at i * (row width).
// A drone slot that is not a drone of the world (worlds with fewer drones) is inactive and
// terminated with reward 0; a drone that is not active any more is terminated (arrived, crashed,
// or the episode terminated) or truncated (the step limit), and its mask is all zeros.
struct VectorRows {
  std::vector<float> obs;           // [env][drone][obs_size]
  std::vector<uint8_t> mask;        // [env][drone][max_nodes] legal actions
  std::vector<int32_t> legal;       // [env][drone][max_legal] the same as node ids, -1 padded
  std::vector<int32_t> num_legal;   // [env][drone] how many of them
  std::vector<float> reward;        // [env][drone] the drone's reward of the last step
  std::vector<uint8_t> terminated;  // [env][drone]
  std::vector<uint8_t> truncated;   // [env][drone]
  std::vector<uint8_t> active;      // [env][drone] it acts at this observation
  std::vector<float> team_reward;   // [env]
  std::vector<uint8_t> done;        // [env] the episode ended at this step
  std::vector<uint8_t> first;       // [env] this observation starts an episode (reset)
  std::vector<int32_t> episode;     // [env] episode index k
  std::vector<int32_t> step;        // [env] steps taken in the episode
  std::vector<int32_t> team_cost;   // [env] sum of drone costs so far
  std::vector<int32_t> arrived;     // [env] drones at their goal so far
  std::vector<int32_t> collisions;  // [env] collision pairs so far
  std::vector<int32_t> num_drones;  // [env]
  std::vector<int32_t> deliveries;  // [env] lifelong: orders delivered so far (0 one-shot)
};

class VectorEnv {
 public:
  VectorEnv(std::vector<WorldSpec> worlds, VectorEnvConfig config = {});
  ~VectorEnv();
  VectorEnv(const VectorEnv&) = delete;
  VectorEnv& operator=(const VectorEnv&) = delete;

  int num_envs() const { return static_cast<int>(worlds_.size()); }
  int max_drones() const { return max_drones_; }
  int max_nodes() const { return max_nodes_; }
  int obs_size() const { return obs_size_; }
  int max_legal() const { return max_legal_; }  // 1 + the largest degree of any map
  int batch_size() const { return batch_.batch_size(); }
  int num_threads() const { return batch_.num_threads(); }
  const World& world(int env) const { return worlds_[env].world; }
  // World env's lifelong rules (nullptr for a one-shot world) and the order events of its last
  // reset or step. Read them only while the world is not in flight (busy).
  const LifelongRules* lifelong(int env) const { return LifelongOf(worlds_[env].world); }
  const std::vector<OrderEvent>& order_events(int env) const { return worlds_[env].events; }
  bool busy(int env) const { return batch_.busy(env); }
  const VectorRows& rows() const { return rows_; }

  // Starts an episode in every world: with a seed, world i restarts from episode 0 with seed
  // `seed + i`; without, each world goes on with its next episode. Waits for queued steps.
  void Reset(std::optional<uint64_t> seed = std::nullopt);
  // One step of every world; actions[env * max_drones + drone] is a node id (ignored for drones
  // that are not active). A world whose episode ended at the previous step is reset instead
  // (Gymnasium's next-step autoreset): its row holds the new episode's first observation.
  void Step(const int32_t* actions);
  // The same for the worlds `env_ids` (actions row r belongs to env_ids[r]), queued on the
  // workers; returns at once. Throws std::invalid_argument for a bad id or a world still busy.
  void Send(const int32_t* actions, const int32_t* env_ids, int count);
  // Waits until `batch_size` sent worlds have finished (all of them when fewer are in flight)
  // and returns their ids in the order they finished. Throws std::logic_error when none is.
  std::vector<int32_t> Recv();
  int in_flight() const;

 private:
  struct Slot {
    World world;
    const ObservationEncoder* encoder = nullptr;
    WorldSpec spec;
    int episode = 0;
    bool needs_reset = false;
    std::vector<NodeId> actions;
    std::vector<OrderEvent> events;  // lifelong: of the last reset or step
    Slot(const WorldSpec& s, const ObservationEncoder* e);
  };

  void ResetWorld(int env);  // next episode of world env, and write its row
  void StepWorld(int env);   // slot.actions already filled
  void WriteRow(int env, const StepResult* result);
  void LoadActions(int env, const int32_t* row);
  void WaitIdle();

  std::vector<Slot> worlds_;
  std::vector<std::unique_ptr<ObservationEncoder>> encoders_;
  int max_drones_ = 0;
  int max_nodes_ = 0;
  int obs_size_ = 0;
  int max_legal_ = 1;
  VectorRows rows_;
  WorldBatch batch_;  // last: its workers stop before the rest is destroyed
};

}  // namespace skylane
