// skylane-learner's command line: every flag, parsed into the trainer's settings and the run's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/train/trainer_config.h"

namespace skylane::learner {

struct LearnerOptions {
  TrainerConfig trainer;  // LearnerDefaults(), the flags, then --paper if given
  std::string map = "near-grid9";
  // --rules drp: MARL-SA under the DRP environment's rules on a maps/drp folder (drp_learner.h).
  RuleSetKind rules = RuleSetKind::kSkylane;
  std::string out_dir = "learner-out";
  std::vector<std::string> methods;  // validated names, in the order given
  int eval_episodes = 1000;
  int max_steps = 0;       // 0 = DefaultMaxSteps of the map
  uint64_t eval_seed = 0;  // 0 = derived from the seed
  int64_t checkpoint_every = 1000;
  bool local = false;
  bool resume = false;
  bool paper = false;
  bool no_optimal = false;
  std::string server = "127.0.0.1:7415";  // the first --server
  std::vector<std::string> servers;       // every --server, in order
  std::string room = "default";           // with --rooms: the rooms' name prefix (PREFIX-k)
  // Rooms flown at once (a learner fed by many rooms, docs/SCALE_OUT.md), round-robin over the
  // servers; 0 = the single-room networked learner (one --server, --room).
  int rooms = 0;
  int64_t step_timeout_ms = 30000;  // networked: longest silence of the server (0 = for ever)
  double solver_ms = 5000;
  double train_steps_scale = 1.0;
  int64_t record_every = 0;  // every N-th training episode into OUT/METHOD.replay.jsonl (0 = off)
  bool shield_lookahead_auto = false;  // H = the map's longest edge in steps + 2
  // --mode lifelong (docs/LIFELONG.md): the search baseline flown in lifelong episodes, no
  // network trained; --eval-episodes episodes (default 10 in this mode) of --horizon steps.
  bool lifelong = false;
  int horizon = 1000;
  double order_rate = 50.0;
  // --mode lifelong --method marl-sa (docs/LIFELONG.md, "Learned drones"): training episodes of
  // --train-horizon steps (evaluation: --horizon), the learner's step cost, the share of the
  // fleet flying the copies in rounds 2.. and in the team evaluation, the input's radius.
  int train_horizon = 2000;
  double step_cost = 0.05;
  double team_share = 1.0;
  int hops = 2;
  double fleet_cost = 0;         // the learner's fleet term (0: off)
  double deviation_margin = 0;   // Q margin a learned move needs over the fleet rule's
  bool eval_last_round = false;  // evaluate only the last round's rows
};

// Parses argv. Returns nothing when the program should exit (--help, or a bad flag: CLI11 has
// printed why), with the exit code in *exit_code.
std::optional<LearnerOptions> ParseLearnerOptions(int argc, char** argv, int* exit_code);

}  // namespace skylane::learner
