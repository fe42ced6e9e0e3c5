// The trainer's settings: method, budget, DQN, reward shaping, exploration, world and search.
#pragma once

#include <cstdint>
#include <memory>

#include "common/core/world.h"
#include "common/features/encoder.h"
#include "common/learn/dqn.h"
#include "common/policy/rollout_policy.h"
#include "common/policy/search_policy.h"
#include "common/train/distil_source.h"
#include "common/train/train_method.h"

namespace skylane {

struct TrainerConfig {
  TrainMethod method = TrainMethod::kMarlSa;
  int drones = 3;
  int rounds = 3;                  // paper: 3
  int episodes_per_round = 30000;  // paper: 30,000
  uint64_t seed = 1;
  DqnConfig dqn;  // hidden sizes, γ, Adam, replay, target net, double DQN
  ActionMask mask = ActionMask::kUnblocked;
  bool search_hint = true;  // τ carries the search module's decision; the skip reads it
  // τ gives each other drone a position and goal block of its own (EncoderLayout::drone_blocks =
  // drones - 1), so the learner knows which drone is where and heading where.
  bool drone_blocks = false;
  bool shield = false;  // frozen copies deviate from the search module only where it is safe
  // The lookahead shield (DqnPolicy): frozen copies and the evaluation deviate only where the
  // world stepped H steps ahead (the others and then every drone on the search module) has no
  // collision. 0 = off.
  int shield_lookahead = 0;
  // Decision-time rollout (RolloutPolicy around the network) of the frozen copies and the
  // evaluation: each decision tries every valid action (and the next plan_depth - 1 decisions after
  // it) in a simulated world and flies the one whose rollout, the network greedy from then on,
  // costs the team least. 0 = off. Training itself (the learner's ε-greedy actions) does not plan.
  int plan_depth = 0;
  // What the other drones fly in the rollout's simulation, written into the weights: the copies
  // of the network, as the frozen copies and a deployed team fly (docs/LEARNING.md).
  PlanOthers plan_others = PlanOthers::kCopies;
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
  // MARL-SA round 1 with a teacher: the first `teacher_episodes` episodes of round 1 are flown by
  // the best response of drone 0 against the search-module drones (SolveBestResponse, at most
  // `teacher_states` world states per task; a task it does not solve is flown by the learner as
  // usual) and stored as demonstrations (DqnConfig's demo_* and margin). 0 = no teacher.
  int teacher_episodes = 0;
  // The teacher in every round, not only the first: the first `teacher_episodes` episodes of
  // round k are flown by the best response of drone 0 against round k's other drones (round
  // k - 1's frozen copy, flown as the environment flies it), so each round learns from its own
  // bound. The demonstrations of one round are dropped at the next (another environment).
  bool teacher_every_round = false;
  // DAgger (Ross et al. 2011) in the teacher's episodes: with probability `dagger_beta` the
  // teacher flies the episode as above; otherwise the learner flies it (ε-greedy) and the teacher
  // labels every decision from the state the learner reached: its plan while the learner follows
  // it, solved again from the world's state (World::Reset(drones, step)) once the learner leaves
  // it. A labelled transition is kept with the demonstrations: TD on the learner's action, the
  // large-margin loss toward the teacher's (Transition::expert).
  bool dagger = false;
  double dagger_beta = 0.5;
  // n-step returns: a transition's target is the discounted reward of the next n decisions plus
  // the discounted value n decisions later (1 = one-step TD).
  int n_step = 1;
  int64_t teacher_states = 20000;
  // Difference rewards (MARL-SA's learner only): each step's learning reward minus the same
  // step's learning reward in the counterfactual episode where the learner flies the search
  // module's actions (the other drones fly their own policy); the counterfactual's steps after
  // the learner's episode ended are credited to its last transition. The sum over an episode is
  // the team's gain over the search module on that task: the other drones' costs that the
  // learner did not change cancel. The counterfactual runs in process (also when the episodes
  // run on a server: the other drones' policy is known to the trainer).
  bool difference_reward = false;
  // Distillation of the rollout (MARL-SA's learner; expert iteration, DAgger-style): every
  // `distil_every`-th episode of a round (its episodes k with k mod distil_every = 0) is flown by
  // the learner, ε-greedy, whoever would have flown it otherwise (the teacher included), and each
  // of its decisions is labelled with the action of the decision-time rollout (RolloutPolicy of
  // depth `distil_depth`) over the learner's network as it is at the episode's start, flown as
  // the evaluation flies it (skip, shield), with the other drones simulated as what they fly this
  // round (round 1: the search module; round k: round k - 1's frozen copy). A labelled transition
  // joins the demonstrations as a DAgger label does: TD on the learner's action, the large-margin
  // loss (DqnConfig's demo_weight and margin) toward the rollout's. kNone = off.
  DistilSource distil = DistilSource::kNone;
  int distil_every = 1;
  int distil_depth = 1;
  // Which of the rollout's labels are kept (a least gain over the network's own action, the
  // network's own action below it, only the learner's greedy decisions; the rest are ordinary
  // transitions), and whether the labelling rollout also flies each branch with the drone on the
  // search module and counts the cheaper (PlanConfig::search_base). Default: every label of the
  // plain rollout.
  DistilFilter distil_filter;
  bool distil_search_base = false;
  WorldConfig world;  // max_steps 0 = DefaultMaxSteps(paths)
  // The learner's input: null = τ (Encoder, from mask, search_hint and drone_blocks); else this
  // encoder with that same layout, e.g. the DRP encoder bound to the environment's world
  // (common/features/drp_encoder.h).
  std::shared_ptr<const Encoder> encoder;
  SearchConfig search;
};
}  // namespace skylane
