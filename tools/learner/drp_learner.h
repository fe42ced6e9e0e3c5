// skylane-learner --rules drp: MARL-SA under the DRP environment's rules, in process, on a DRP
// map folder (docs/DRP.md, "MARL-SA under DRP rules").
#pragma once

#include "learner_options.h"

namespace skylane::learner {

// Trains the methods of `o` (marl-sa, or the search module for its curve) on the DRP map
// `o.map` (a folder name under maps/drp, or a map_NAME/ folder path) with the DRP encoder, writes
// METHOD.csv, METHOD.weights (drp-tau-v1) and summary.json (greedy flights of held-back tasks,
// the challenge's cost) to o.out_dir. Returns the exit code. Throws std::invalid_argument on an
// option that does not apply under DRP rules.
int RunDrpLearner(const LearnerOptions& o);

}  // namespace skylane::learner
