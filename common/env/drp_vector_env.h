// N DRP episodes stepped together on a thread pool, with next-step autoreset and async send/recv.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "common/core/graph.h"
#include "common/drp/drp_episode.h"
#include "common/env/world_batch.h"

namespace skylane {

// The drop-in's random task draw (skylane.drp.DrpEnv._draw_missing) on numpy's legacy global
// generator: np.random.seed(s) is MT19937 init_genrand(s), and np.random.choice(nodes) is
// nodes[k] with k the first `next_uint32() & mask` not above len - 1 (mask: the smallest
// 2^b - 1 covering it; nothing drawn when one node is left). Starts are drawn first, each
// removed from the candidates, then goals among the nodes that are not starts; a given (non-empty)
// list is kept and draws nothing.
class DrpTaskDraw {
 public:
  explicit DrpTaskDraw(uint32_t seed = 1) : mt_(seed) {}
  void Seed(uint32_t seed) { mt_.seed(seed); }
  void Draw(int num_nodes, int num_drones, const std::vector<NodeId>& fixed_starts,
            const std::vector<NodeId>& fixed_goals, std::vector<NodeId>* starts,
            std::vector<NodeId>* goals);

 private:
  NodeId Choice(std::vector<NodeId>* nodes);  // picks one and removes it
  std::mt19937 mt_;
};

struct DrpVectorEnvConfig {
  int num_envs = 1;
  int num_drones = 3;
  DrpConfig drp;
  // The task of every world (one list of num_drones nodes), or of each world (num_envs lists);
  // empty: drawn at every reset as above, world i's generator seeded `seed + i`.
  std::vector<std::vector<NodeId>> starts, goals;
  uint32_t seed = 1;
  // Per node, the order its available actions are listed in (the drop-in's reference order);
  // empty: the core's (the node, then its neighbours).
  std::vector<std::vector<NodeId>> avail_order;
  int num_threads = 1;
  int batch_size = 0;  // worlds Recv returns; 0 = every world
  int spin_us = 200;
  double parallel_min_us = 50.0;  // as VectorEnvConfig: small batches step on the caller alone
};

// The rows of every world, world-major: world i's entries start at i * (row width).
struct DrpVectorRows {
  std::vector<double> obs;          // [env][drone][2 |V|] onehot_fov, DrpEpisode::Observation
  std::vector<uint8_t> mask;        // [env][drone][|V|] available actions
  std::vector<int32_t> legal;       // [env][drone][max_legal] the same, listed, -1 padded
  std::vector<int32_t> num_legal;   // [env][drone]
  std::vector<double> reward;       // [env][drone] of the last step (0 at a reset)
  std::vector<uint8_t> drone_done;  // [env][drone] the episode's per-drone done flags
  std::vector<double> wait;         // [env][drone] info "wait"
  std::vector<double> distance;     // [env][drone] info "distance_from_start"
  std::vector<int32_t> starts;      // [env][drone] the episode's task
  std::vector<int32_t> goals;       // [env][drone]
  std::vector<uint8_t> goal;        // [env] info "goal"
  std::vector<uint8_t> collision;   // [env] info "collision"
  std::vector<uint8_t> timeup;      // [env] info "timeup"
  std::vector<int32_t> step;        // [env] info "step"
  std::vector<uint8_t> done;        // [env] the episode ended at this step
  std::vector<uint8_t> first;       // [env] this observation starts an episode
  std::vector<int32_t> episode;     // [env] episode index k (0 = the first since the seed)
  std::vector<int8_t> outcome;      // [env] DrpOutcome of the episode so far
};

class DrpVectorEnv {
 public:
  DrpVectorEnv(std::shared_ptr<const Graph> graph, DrpVectorEnvConfig config);
  ~DrpVectorEnv();
  DrpVectorEnv(const DrpVectorEnv&) = delete;
  DrpVectorEnv& operator=(const DrpVectorEnv&) = delete;

  int num_envs() const { return static_cast<int>(worlds_.size()); }
  int num_drones() const { return num_drones_; }
  int num_nodes() const { return num_nodes_; }
  int obs_size() const { return 2 * num_nodes_; }
  int max_legal() const { return max_legal_; }
  int batch_size() const { return batch_.batch_size(); }
  int num_threads() const { return batch_.num_threads(); }
  const DrpEpisode& episode(int env) const { return worlds_[env].episode; }
  bool busy(int env) const { return batch_.busy(env); }
  const DrpVectorRows& rows() const { return rows_; }

  // Starts an episode in every world: with a seed, world i's generator is reseeded `seed + i`
  // and draws one task first (as the drop-in's constructor does), so its episodes are those of
  // np.random.seed(seed + i) followed by skylane.drp.DrpEnv(..., [], [], ...) and its resets.
  // Without, each world goes on with its next episode. Waits for queued steps.
  void Reset(std::optional<uint32_t> seed = std::nullopt);
  // One step of every world; actions[env * num_drones + drone] is a node id (anything else
  // waits, as an unavailable action does). A world whose episode ended at the previous step is
  // reset instead (next-step autoreset): its actions are ignored.
  void Step(const int32_t* actions);
  // The same for the worlds env_ids (actions row r is env_ids[r]'s), queued on the workers.
  void Send(const int32_t* actions, const int32_t* env_ids, int count);
  // Waits for batch_size sent worlds (all when fewer are in flight); their ids, as finished.
  std::vector<int32_t> Recv();
  int in_flight() const;

 private:
  struct Slot {
    DrpEpisode episode;
    DrpTaskDraw draw;
    int episode_index = -1;
    bool needs_reset = false;
    std::vector<NodeId> actions;
    std::vector<NodeId> starts, goals;
    std::vector<NodeId> scratch;
    std::vector<double> obs;
    Slot(std::shared_ptr<const Graph> g, const DrpConfig& c) : episode(std::move(g), c) {}
  };

  void DrawFirst(int env);  // the constructor's draw of the drop-in
  void ResetWorld(int env);
  void StepWorld(int env);
  void WriteRow(int env, bool first);
  void LoadActions(int env, const int32_t* row);
  void WaitIdle();

  std::shared_ptr<const Graph> graph_;
  DrpVectorEnvConfig config_;
  std::vector<Slot> worlds_;
  int num_drones_ = 0;
  int num_nodes_ = 0;
  int max_legal_ = 1;
  DrpVectorRows rows_;
  WorldBatch batch_;  // last: its workers stop before the rest is destroyed
};

}  // namespace skylane
