#include "common/train/trainer_presets.h"

namespace skylane {

TrainerConfig LearnerDefaults() {
  TrainerConfig tc;
  tc.dqn = DqnConfig::Default(0);
  tc.dqn.hidden.clear();  // filled with |V| by the trainer unless set
  tc.dqn.input_skip = 3.0;
  tc.dqn.output_init_scale = 0.1;
  tc.dqn.gamma = 0.99;
  tc.episodes_per_round = 30000;
  return tc;
}

void ApplyPaperPreset(TrainerConfig* config) {
  TrainerConfig& tc = *config;
  tc.mask = ActionMask::kNone;
  tc.dqn.target_network = false;
  tc.dqn.double_dqn = false;
  tc.dqn.input_skip = 0.0;
  tc.dqn.output_init_scale = 1.0;
  tc.search_hint = false;
  tc.collision_penalty = 0.0;
  tc.reward_scale = 1.0;
  tc.discount_per_step = false;
  tc.dqn.gamma = 0.9;
  tc.eps_start_first = 1.0;
  tc.eps_start_later = 0.2;
  tc.dqn.prioritized = false;  // uniform replay, plain team reward
  tc.difference_reward = false;
}

}  // namespace skylane
