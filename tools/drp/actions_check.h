// Replaying a joint-actions file (`skylane-drp score --actions-out`) through the C++ DRP world.
#pragma once

#include <string>
#include <vector>

#include "score.h"

namespace skylane::drp {

struct ActionsCheck {
  int problems = 0;       // problems of the file replayed
  int collisions = 0;     // of them, with a collision
  int all_arrived = 0;    // of them, every drone on its goal at the end
  double final_cost = 0;  // sum over them of the challenge's cost (100 for a drone never there)
  std::string first_collision;  // "problem P step S" of the first collision, empty when none
};

// Steps each problem of `actions_path` ({"problems":[{"id", "actions":[[a0, a1, ...], ...]}]})
// through the DRP episode under the challenge's settings, from the problem's starts; a problem
// whose actions stop before its episode ends continues with every drone choosing its goal
// (unavailable: it waits). Throws std::runtime_error naming the file, the problem and the value
// for an id not among `problems`, a row of the wrong width or an action that is not a node.
ActionsCheck CheckActions(const std::string& actions_path, const std::vector<Problem>& problems,
                          const std::string& maps_dir);

}  // namespace skylane::drp
