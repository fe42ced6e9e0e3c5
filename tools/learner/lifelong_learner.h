// skylane-learner --mode lifelong --method marl-sa: MARL-SA in a lifelong fleet. One drone learns
// a DQN among fleet-rule drones, then the others fly its frozen copy, round after round; every
// learned move goes through the lookahead shield. The world is the one that steps.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "common/core/world_config.h"
#include "common/learn/dqn.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/search_policy.h"

namespace skylane {

struct LifelongLearnerOptions {
  int drones = 20;
  int rounds = 2;
  int episodes_per_round = 4;
  int train_horizon = 2000;   // steps of a training episode
  int horizon = 5000;         // steps of an evaluation episode
  double order_rate = 100.0;  // orders per 1,000 steps
  uint64_t seed = 1;          // training episode g: starts of GenerateTask(|V|, drones, seed, g),
                              // orders of the stream MixSeed(seed, g)
  uint64_t eval_seed = 2;     // evaluation episode k: the same with eval_seed (held back)
  int eval_episodes = 2;
  WorldConfig world;    // on_collision; vanish_at_goal and max_steps are set here
  SearchConfig search;  // the other drones' rule (and the hint); vanish_at_goal is set false
  DqnConfig dqn;        // hidden, lr, gamma (per step), batch, replay, target, skip
  int hops = 2;         // the encoder's neighbourhood radius
  // Reward per step of the learner while it has an order: step_cost * (progress - 1), where
  // progress is how much its order's remaining shortest-path steps fell; plus delivery_reward
  // at a delivery, which ends the transition (terminal). So every wasted step (a wait, a detour
  // step) costs step_cost.
  double step_cost = 0.05;
  double delivery_reward = 1.0;
  // The fleet term: when the learner's move leaves the fleet rule's, its reward also falls by
  // fleet_cost * step_cost per step the other drones with an order stand still more over the
  // shield's lookahead (the world stepped with its move, then every drone on the fleet rule)
  // than with the fleet rule's move (a difference reward; negative when the move frees others).
  // 0: off.
  double fleet_cost = 0;
  // A greedy learned move other than the fleet rule's is flown only when its Q exceeds the fleet
  // rule's move's by more than this (its Q is lowered by it before the argmax; 0: off).
  double deviation_margin = 0;
  double eps_first = 0.2;  // round 1's initial epsilon
  double eps_later = 0.05;
  double eps_end = 0.02;
  double eps_decay_fraction = 0.5;  // of a round's episodes
  int train_every = 1;              // minibatch updates after every K-th transition
  int shield_horizon = 0;           // 0: the map's longest edge in steps + 2
  // Rounds 2..: the share of the other drones (lowest ids after the learner first) that fly the
  // frozen copy; the rest fly the fleet rule. The evaluation's team: this share of every drone.
  double team_share = 1.0;
  // Evaluation rows besides the fleet rule and the learned ones: drone 0 flying random legal
  // moves through the same shield among fleet-rule drones.
  bool eval_random = true;
  // Only the last round's rows (and the fleet rule and the random drone) are evaluated: the
  // earlier rounds' team rows cost the most, every drone deciding through the shield.
  bool eval_last_round_only = false;
  // Polled at every step of every training and evaluation episode; once it returns true the run
  // throws LifelongStopped (lifelong_stopped.h): the rounds already trained have their weights
  // on disk, nothing else is written. Empty: never stops.
  std::function<bool()> stop_requested;
};

// Trains and evaluates; writes OUT/marl-sa.weights (the final network; encoder "lifelong-v1" in
// its metadata) and OUT/marl-sa.roundK.weights. Returns the summary (training per episode, and
// per evaluation configuration: deliveries, deliveries_per_1000_steps, mean/p95 service steps,
// collisions, longest stuck, the learned drones' deliveries, decisions, deviations from the fleet
// rule and moves the shield refused). Progress goes to spdlog. Throws std::invalid_argument on a
// bad option, LifelongStopped when options.stop_requested() turns true.
nlohmann::json TrainLifelongMarlSa(std::shared_ptr<const ShortestPaths> paths,
                                   const LifelongLearnerOptions& options,
                                   const std::filesystem::path& out_dir);

}  // namespace skylane
