// The trainer's named settings: skylane-learner's defaults and the paper's literal variant.
#pragma once

#include "common/train/trainer_config.h"

namespace skylane {

// What skylane-learner starts from before its flags: one hidden layer of |V| (filled in by the
// trainer), the search-module skip (input_skip 3), a small output layer, γ 0.99 per step.
TrainerConfig LearnerDefaults();

// The paper's DQN variant (skylane-learner --paper), applied over whatever flags set: γ = 0.9
// per decision, no target network, no double DQN, no action mask, no search hint or skip, plain
// team reward without a collision penalty (and no difference reward), uniform replay, ε from 1.0
// (round 1) and 0.2 (later rounds).
void ApplyPaperPreset(TrainerConfig* config);

}  // namespace skylane
