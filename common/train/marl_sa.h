// MARL-SA training (SPEC §3, paper §4.3) and its baselines over an environment interface, so the
// same loop runs in process (LocalEnvironment) and against skylane-server (a networked one).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "common/learn/dqn.h"
#include "common/learn/encoder.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/policy/search_policy.h"

namespace skylane {

enum class TrainMethod : uint8_t {
  kMarlSa,       // one learner; the others: search in round 1, then the learner's frozen copy
  kIndependent,  // every drone its own DQN, all learning from zero at once
  kShared,       // one DQN used and trained by every drone at once
  kSearch,       // the search module only (no learning; the same episodes for the curves)
};
TrainMethod ParseTrainMethod(const std::string& text);  // marl-sa|independent|shared|search
const char* ToString(TrainMethod m);

// Where the episodes happen. The trainer flies the drones in `controlled`; the environment flies
// the others itself (local: in process; networked: skylane-drone processes) with the policy set
// by SetOthersPolicy.
class TrainingEnvironment {
 public:
  virtual ~TrainingEnvironment() = default;
  virtual void Reset(const Task& task, const std::vector<bool>& controlled) = 0;
  virtual std::span<const DroneState> drones() const = 0;
  virtual int step() const = 0;
  virtual bool done() const = 0;
  // actions[i] for controlled drones; the entries of the other drones are ignored.
  virtual StepResult Step(const std::vector<NodeId>& actions) = 0;
  // Non-controlled drones switch to this policy from the next episode: empty bytes = the search
  // module; otherwise format kDqnWeightsFormat and the weight bytes, frozen and greedy.
  virtual void SetOthersPolicy(const std::string& format, const std::string& bytes,
                               int version) = 0;
};

// The in-process environment: a World plus a Policy for every drone the trainer does not fly.
class LocalEnvironment : public TrainingEnvironment {
 public:
  LocalEnvironment(std::shared_ptr<const ShortestPaths> paths, WorldConfig world,
                   SearchConfig search);
  void Reset(const Task& task, const std::vector<bool>& controlled) override;
  std::span<const DroneState> drones() const override { return world_.drones(); }
  int step() const override { return world_.step(); }
  bool done() const override { return world_.done(); }
  StepResult Step(const std::vector<NodeId>& actions) override;
  void SetOthersPolicy(const std::string& format, const std::string& bytes, int version) override;
  const World& world() const { return world_; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  World world_;
  std::shared_ptr<SearchPolicy> search_;
  std::unique_ptr<Policy> frozen_;
  std::vector<bool> controlled_;
  std::vector<NodeId> joint_;
};

struct TrainerConfig {
  TrainMethod method = TrainMethod::kMarlSa;
  int drones = 3;
  int rounds = 3;                  // paper: 3
  int episodes_per_round = 30000;  // paper: 30,000
  uint64_t seed = 1;
  DqnConfig dqn;  // hidden sizes, γ, Adam, replay, target net, double DQN
  ActionMask mask = ActionMask::kUnblocked;
  bool search_hint = true;  // τ carries the search module's decision; the skip reads it
  bool shield = false;      // frozen copies deviate from the search module only where it is safe
  // Learning reward = scale * (team reward - collision_penalty * collisions). 0 = automatic:
  // 10 / (drones * mean shortest-path steps between two nodes), so a typical episode's team cost
  // is ~10 units on every map (and input_skip means the same on every map).
  double reward_scale = 0.0;
  double collision_penalty = 100.0;  // extra cost of a collision, in steps (a crash must not
                                     // look cheaper than flying on)
  bool discount_per_step = true;     // γ^k over a k-step transition (false: γ per decision)
  double eps_start_first = 0.3;      // ε at the start of MARL-SA round 1 (the learner starts
                                     // near the search module through the skip)
  double eps_start_later = 0.1;      // ε at the start of rounds 2..
  double eps_start_baselines = 1.0;  // ε at the start of independent/shared (from zero)
  double eps_end = 0.02;
  double eps_decay_fraction = 0.5;  // ε reaches eps_end after this fraction of a round
  bool baseline_skip = false;       // independent/shared also get the skip (default: no prior)
  bool clear_memory_each_round = true;
  int updates_per_transition = 1;
  // Updates run after every `train_every`-th transition a network receives (DQN's "update
  // frequency"; Mnih et al. 2015 used 4). 1 = after every transition.
  int train_every = 1;
  int baseline_train_every = 0;  // the same for independent/shared (0 = train_every)
  WorldConfig world;             // max_steps 0 = DefaultMaxSteps(paths)
  SearchConfig search;
};

// One row of the learning curve.
struct EpisodeRecord {
  int64_t episode = 0;  // 0-based over the whole run
  int round = 1;
  int drones = 0;
  int arrived = 0;
  int team_cost = 0;
  bool collision = false;
  bool truncated = false;
  int steps = 0;
  double epsilon = 0.0;
  double loss = 0.0;  // mean TD loss of the updates in this episode (0 when none)
};
std::string EpisodeCsvHeader();
std::string EpisodeCsvRow(const EpisodeRecord& r);

struct TrainerProgress {
  int64_t episode = 0;
  int64_t total = 0;
  int round = 1;
  double epsilon = 0.0;
};

class Trainer {
 public:
  Trainer(std::shared_ptr<const ShortestPaths> paths, TrainerConfig config,
          TrainingEnvironment* env);

  // Runs the remaining episodes (from a restored checkpoint if any). `on_episode` sees every
  // record; `checkpoint` is called every `checkpoint_every` episodes (0 = never) and at round
  // ends with the trainer state's bytes.
  void Run(const std::function<void(const EpisodeRecord&)>& on_episode,
           const std::function<void(const std::string&)>& checkpoint, int64_t checkpoint_every);

  int64_t episode() const { return episode_; }
  int64_t total_episodes() const;
  const TrainerConfig& config() const { return config_; }
  const Encoder& encoder() const { return *encoder_; }
  int num_learners() const { return static_cast<int>(dqns_.size()); }
  const Dqn& learner(int i) const { return *dqns_[i]; }
  // Weight bytes (with metadata) of learner i's current network.
  std::string WeightBytes(int i) const;
  // Policies for a greedy evaluation with `drones` drones: the deployed configuration of the
  // method (MARL-SA and shared: every drone uses the (final) network; independent: drone i uses
  // network i mod the number of networks; search: the search module).
  std::vector<std::unique_ptr<Policy>> EvaluationPolicies(int drones) const;

  std::string SerializeState() const;
  void RestoreState(const std::string& bytes);  // throws on a mismatching configuration

 private:
  void TrainEpisode(const std::function<void(const EpisodeRecord&)>& on_episode);
  void BeginRound(int round);
  double Epsilon() const;
  int RoundOf(int64_t episode) const;
  std::string ConfigFingerprint() const;

  std::shared_ptr<const ShortestPaths> paths_;
  TrainerConfig config_;
  TrainingEnvironment* env_;
  std::shared_ptr<const SearchPolicy> search_;
  std::shared_ptr<const Encoder> encoder_;
  std::vector<std::unique_ptr<Dqn>> dqns_;  // marl-sa/shared: 1; independent: one per drone
  std::vector<int64_t> remembered_;         // transitions each network has received
  Rng act_rng_;
  int64_t episode_ = 0;
  int round_started_ = 0;  // last round whose BeginRound ran
  int others_version_ = 0;
  std::string others_bytes_;  // the frozen copy the non-learning drones fly (MARL-SA rounds 2..)
};

// Greedy evaluation of per-drone policies on `tasks` (every drone's policy from `policies`).
EvalMetrics Evaluate(const ShortestPaths& paths, const WorldConfig& world,
                     std::span<const Task> tasks, std::span<Policy* const> policies);

}  // namespace skylane
