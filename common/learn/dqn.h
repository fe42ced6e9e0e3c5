// A deep Q-network learner (docs/LEARNING.md): MLP + replay memory + minibatch squared-TD updates,
// with optional target network, double DQN and action masking; versioned weight bytes.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/core/rng.h"
#include "common/learn/adam.h"
#include "common/learn/mlp.h"
#include "common/learn/replay_memory.h"
#include "common/learn/sum_tree.h"

namespace skylane {

// Linear decay from `start` to `end` over `decay_steps` calls, then constant.
struct EpsilonSchedule {
  double start = 1.0;
  double end = 0.05;
  int64_t decay_steps = 20000;
  double At(int64_t t) const;
};

struct DqnConfig {
  std::vector<int> hidden;  // hidden layer sizes; the paper: one layer of |V| units
  double gamma = 0.9;       // paper: 0.9
  AdamConfig adam;
  int batch_size = 64;
  int replay_capacity = 50000;
  int learn_starts = 500;      // transitions in memory before the first update
  bool target_network = true;  // bootstrap from a periodically synced copy
  int target_sync = 500;       // updates between target syncs
  bool double_dqn = false;     // a* from the online net, value from the target net
  bool action_mask = true;     // argmax / max only over the valid actions given with τ
  EpsilonSchedule epsilon;
  uint64_t seed = 1;
  // Q(τ, a) = MLP(τ)_a + input_skip * τ[a]: a fixed identity skip from the first |A| inputs to
  // the outputs. With the encoder's layout τ[a] = coll(V)_a + 1, so input_skip > 0 starts the
  // learner at the search module's preferences (argmax coll) instead of at random. 0 = off.
  double input_skip = 0.0;
  int skip_offset = 0;
  // true: the skip is part of Q (a prior that learning gradually overrides). false: a policy bias
  // only: actions (acting and bootstrapping) are argmax(Q + skip·τ[offset+a]) while Q learns the
  // value of that policy without it, so the learner deviates from the hinted action only where
  // its Q says another action is better by more than `input_skip`.
  bool skip_in_q = true;  // the skip reads τ[skip_offset + a] (the encoder's coll or hint block)
  double output_init_scale = 1.0;  // multiplies the output layer's initial weights

  // Learning from demonstrations (DQfD, Hester et al. 2018): transitions given to RememberDemo
  // are kept in a memory of their own that the learner's transitions never overwrite, and
  // `demo_fraction` of every minibatch is drawn from it once it is not empty. A demonstration
  // gets the ordinary TD loss plus `demo_weight` × the large-margin loss
  //   max_a [S(τ, a) + margin·(a ≠ a_E)] − S(τ, a_E)
  // over the actions allowed in τ, where S is the acting score (Q plus the skip) and a_E the
  // teacher's action: the teacher's action must score `margin` above every other one.
  int demo_capacity = 50000;
  double demo_fraction = 0.25;
  double demo_weight = 1.0;
  double margin = 0.8;

  // Prioritised replay (Schaul et al. 2016, proportional): the learner's own transitions are drawn
  // with probability p_i^alpha / sum_k p_k^alpha, p_i = |TD error| + priority_eps from the last
  // time i was replayed (new transitions: the largest p so far), one draw per equal slice of the
  // total (stratified); the squared TD loss of sample i is weighted by (N P(i))^-beta divided by
  // the batch's largest such weight, beta rising linearly from priority_beta to 1 over
  // priority_beta_updates updates. Demonstrations stay uniform. false = uniform replay.
  bool prioritized = false;
  double priority_alpha = 0.6;
  double priority_beta = 0.4;
  int64_t priority_beta_updates = 50000;
  double priority_eps = 0.01;

  // The paper's variant (§4.3, Eq. 3): y = r + γ max_a' Q(τ', a'; θ) with the same θ, no
  // target network, no double DQN, no masking (every node is an action; a non-neighbour waits).
  static DqnConfig Paper(int num_nodes);
  // Our default for MARL-SA: paper sizes plus target network and action masking.
  static DqnConfig Default(int num_nodes);
};

// The bytes of a saved network: "SKYDQN01", version, a JSON metadata string (encoder settings,
// masking, provenance), the layer sizes and float32 weights, an FNV-1a 64 checksum of all the
// bytes before it. These exact bytes are the payload of the network's policy-update message
// (format tag kDqnWeightsFormat). Version 2 fixed the checksum's offset basis (version 1 had a
// digit missing); version-1 files are refused with a message saying so.
constexpr const char* kDqnWeightsFormat = "skylane.dqn.v1";
constexpr uint32_t kDqnWeightsVersion = 2;
std::string SerializeNetwork(const Mlp& net, const std::string& metadata_json);
// Throws std::runtime_error naming `what` (e.g. the file) on bad magic/version/checksum/size.
Mlp DeserializeNetwork(const std::string& bytes, std::string* metadata_json,
                       const std::string& what = "weights");

// τ[offset + a] (the skip term); entries of `v` are in increasing index order.
inline MlpScalar SkipInput(const SparseVector& v, int offset, int a) {
  const uint32_t want = static_cast<uint32_t>(offset + a);
  for (int k = 0; k < v.nnz() && v.index[k] <= want; ++k) {
    if (v.index[k] == want) return v.value[k];
  }
  return 0;
}
// Adds the skip term to a vector of Q values of one state.
void AddSkip(const SparseVector& v, double input_skip, int offset, std::vector<MlpScalar>* q);

// Greedy action over `valid` (all outputs when empty); ties go to the lowest index.
int ArgmaxQ(std::span<const MlpScalar> q, std::span<const int> valid);

class Dqn {
 public:
  Dqn(int input_size, int num_actions, DqnConfig config);

  const DqnConfig& config() const { return config_; }
  const Mlp& net() const { return net_; }
  Mlp& mutable_net() { return net_; }
  const Mlp& target_net() const { return config_.target_network ? target_ : net_; }
  int num_actions() const { return net_.output_size(); }
  int input_size() const { return net_.input_size(); }

  void QValues(const SparseVector& state, std::vector<MlpScalar>* q) const;
  int Greedy(const SparseVector& state, std::span<const int> valid) const;
  // ε-greedy: with probability epsilon a uniform action from `valid` (or all actions if it is
  // empty or masking is off), else Greedy. Uses and advances `rng`.
  int Act(const SparseVector& state, std::span<const int> valid, double epsilon, Rng& rng) const;

  void Remember(const Transition& t);
  // Empties the replay memory (and its priorities); the demonstrations stay.
  void ClearMemory();
  // A teacher's transition (t.valid: the actions allowed in t.state, t.action among them).
  void RememberDemo(const Transition& t);
  const ReplayMemory& demos() const { return demos_; }
  void ClearDemos() { demos_.Clear(); }
  // The large-margin loss of the last Update over its demonstration samples (mean; 0 if none).
  double last_margin_loss() const { return last_margin_loss_; }
  // One minibatch update when the memory holds >= learn_starts transitions; returns the mean
  // squared TD error before the step, or a negative value when no update was made.
  double Update();
  int64_t updates() const { return updates_; }
  void SyncTarget() { target_ = net_; }

  const ReplayMemory& memory() const { return memory_; }
  // Prioritised replay: the priority (p^alpha) of memory slot i, and the importance-sampling
  // weights of the last Update's agent samples (1 without prioritised replay).
  double priority(int i) const { return priorities_.Get(i); }
  const std::vector<double>& last_weights() const { return weights_; }
  // The memory slots the last Update drew (its agent samples, in batch order).
  const std::vector<int>& last_samples() const { return sample_; }
  double Beta() const;
  Rng& rng() { return rng_; }

  // Full learner state (weights, target, Adam, memory, counters, rng) for checkpoints.
  std::string SerializeState() const;
  void RestoreState(const std::string& bytes);

 private:
  DqnConfig config_;
  Mlp net_;
  Mlp target_;
  Adam adam_;
  ReplayMemory memory_;
  ReplayMemory demos_;
  SumTree priorities_;           // p^alpha per memory slot (prioritised replay only)
  double max_priority_ = 1.0;    // the largest p (before alpha) so far: new transitions get it
  std::vector<double> weights_;  // importance-sampling weights of the last batch's agent samples
  Rng rng_;
  int64_t updates_ = 0;
  double last_margin_loss_ = 0.0;
  // Scratch space reused across updates (no allocation in the steady state).
  MlpGradients grads_;
  SparseBatch states_, nexts_;
  Mlp::Cache cache_, cache_next_, cache_next_online_;
  std::vector<int> sample_, demo_sample_;
  std::vector<const Transition*> batch_;
  MlpMatrix d_full_;
  SelectedOutputGrad d_out_;
  MlpMatrix q_next_;
  MlpMatrix wt_online_, wt_target_;
};

}  // namespace skylane
