// The MARL-SA trainer and its baselines: rounds of episodes over a TrainingEnvironment, one
// learner among search-module drones that then fly its frozen copy; checkpoints of its state.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/core/rng.h"
#include "common/features/encoder.h"
#include "common/learn/dqn.h"
#include "common/learn/dqn_policy.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/rollout_policy.h"
#include "common/policy/search_policy.h"
#include "common/solver/best_response.h"
#include "common/train/distil_source.h"
#include "common/train/episode_record.h"
#include "common/train/trainer_config.h"
#include "common/train/training_environment.h"

namespace skylane {

// What the best-response teacher did (MARL-SA round 1, TrainerConfig::teacher_episodes).
struct TeacherStats {
  int64_t episodes = 0;         // episodes flown by the teacher
  int64_t unsolved = 0;         // tasks it did not solve within teacher_states (learner flew)
  int64_t demonstrations = 0;   // transitions stored as demonstrations
  int64_t deviations = 0;       // of those, where the teacher left the search module's choice
  int64_t outside_mask = 0;     // of those, where its action was outside the action mask
  int64_t states_expanded = 0;  // world states the teacher expanded in total
  // DAgger (TrainerConfig::dagger): episodes the learner flew under the teacher's labels, the
  // decisions labelled, those where the learner's action was not the teacher's, and the times the
  // teacher solved again from a mid-episode state (and failed to).
  int64_t dagger_episodes = 0;
  int64_t labels = 0;
  int64_t disagreements = 0;
  int64_t resolves = 0;
  int64_t resolves_unsolved = 0;
};

// What the distillation did (TrainerConfig::distil): episodes the learner flew under the
// rollout's labels, the decisions labelled, those where the learner's action was not the
// rollout's, the labels outside the action mask
// (added to the transition's allowed actions).
struct DistilStats {
  int64_t episodes = 0;
  int64_t labels = 0;
  int64_t disagreements = 0;
  int64_t outside_mask = 0;
  // With a DistilFilter: decisions left unlabelled (ordinary transitions), and labels replaced
  // by the network's own action (DistilFilter::anchor).
  int64_t unlabelled = 0;
  int64_t anchored = 0;
};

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
  // ends with the trainer state's bytes. `should_stop` (if set) is asked before every episode:
  // once it says true, Run checkpoints and returns false. Returns true when every episode ran.
  bool Run(const std::function<void(const EpisodeRecord&)>& on_episode,
           const std::function<void(const std::string&)>& checkpoint, int64_t checkpoint_every,
           const std::function<bool()>& should_stop = {});

  int64_t episode() const { return episode_; }

  // Concurrent episodes (a learner fed by several rooms at once: tools/learner/room_pool.h). The
  // caller serializes every call and flies several episodes at once, each on its own environment;
  // Run is then not used. ResendOthersPolicy first (a resumed run's round), then EnterRound(r)
  // before round r's first episode once every episode of the round before has ended (MARL-SA:
  // the others' new policy through the constructor's environment, the memory cleared), and
  // SetEpisodesDone(r * E) once round r's episodes have all ended (its network is kept).
  void ResendOthersPolicy();
  void EnterRound(int round);
  // Trains episode `episode` (its round, ε, teacher and DAgger choice) on `env`, whose next
  // episode has the task `task`. The record is returned; episode() is not moved.
  EpisodeRecord FlyEpisode(int64_t episode, TrainingEnvironment* env, const Task& task);
  // Every episode before `episodes` has ended: episode() moves there, and each round ending on
  // the way keeps its network (round_weights()). Throws std::invalid_argument when `episodes` is
  // before episode() or past the total.
  void SetEpisodesDone(int64_t episodes);
  // Over the whole run, the episodes before a restored checkpoint included.
  const TeacherStats& teacher_stats() const { return teacher_stats_; }
  // Over the whole run, as teacher_stats().
  const DistilStats& distil_stats() const { return distil_stats_; }
  // MARL-SA: the learner's weight bytes (WeightBytes(0)) at the end of each finished round, in
  // order (round k at index k - 1), those finished before a restored checkpoint included (empty
  // strings for those before a version-3 checkpoint).
  const std::vector<std::string>& round_weights() const { return round_weights_; }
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

  // The checkpoint bytes: magic, version, the state (with round_weights() and teacher_stats()),
  // an FNV-1a 64 checksum of all before it.
  std::string SerializeState() const;
  // Throws std::runtime_error naming `what` (e.g. the file) on a bad magic, version or checksum
  // (all checked before any field is used), a field out of range, or a mismatching configuration.
  // A version-3 checkpoint (no round weights, no teacher counts) is read with the finished
  // rounds' weights unknown (empty) and the teacher counts at 0: restored_without_history().
  void RestoreState(const std::string& bytes, const std::string& what = "checkpoint");
  bool restored_without_history() const { return restored_without_history_; }

 private:
  // The decision-time lookahead the frozen copies and the evaluation fly with (config's
  // plan_depth, in this trainer's learning reward).
  PlanConfig Plan() const;
  void TrainEpisode(const std::function<void(const EpisodeRecord&)>& on_episode);
  void BeginRound(int round);
  double Epsilon(int64_t episode) const;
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
  std::vector<std::string> round_weights_;  // see round_weights()
  // The teacher's own world and search drones (only with teacher_episodes > 0).
  std::unique_ptr<World> teacher_world_;
  std::unique_ptr<SearchPolicy> teacher_search_;
  // What the other drones fly this round as seen in process: round k - 1's frozen copy, built
  // from others_bytes_ when the round changes (null in round 1: the search module).
  struct FrozenCopy {
    std::unique_ptr<Policy> policy;
    int version = -1;
  };
  // `copy`'s policy, rebuilt if the round changed, or `search` in round 1.
  Policy* OthersPolicy(FrozenCopy* copy, Policy* search);
  FrozenCopy teacher_others_;  // the copy the teacher answers
  TeacherStats teacher_stats_;
  bool restored_without_history_ = false;
  // The teacher's action sequence for this episode, or empty when the learner flies.
  std::vector<NodeId> TeacherActions(const Task& task, int64_t episode);
  // The best response of drone 0 from teacher_world_'s current state against this round's others.
  BestResponseResult SolveTeacher();
  // Difference rewards: the learning reward of each step of `task` flown with drone 0 on the
  // search module and the others on their round's policy.
  std::vector<double> CounterfactualRewards(const Task& task);
  // Distillation: whether `episode` is labelled by the rollout, and the labeller (a RolloutPolicy
  // around a copy of the learner's network now, the others modelled as this round's).
  bool DistilEpisode(int64_t episode) const;
  std::unique_ptr<DistilLabeller> MakeLabeller();
  FrozenCopy distil_others_;  // the copy the labeller's simulation flies as the other drones
  DistilStats distil_stats_;
  std::unique_ptr<World> cf_world_;
  std::unique_ptr<SearchPolicy> cf_search_;
  FrozenCopy cf_others_;  // the copy the counterfactual episodes fly
};
}  // namespace skylane
