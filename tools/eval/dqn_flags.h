// The values of --policy dqn's flags that other parts of skylane-eval read (dqn_policies.cpp).
#pragma once

#include <string>

namespace skylane::eval {

// --weights FILE ("" when not given).
const std::string& DqnWeightsFlag();
// --dqn-among-search: only drone 0 flies the network.
bool DqnAmongSearchFlag();
// The flags of the one-shot network's decision-time rollout and second network that were given
// (e.g. "--plan-depth"), "" when none was.
std::string DqnOneShotOnlyFlagGiven();

}  // namespace skylane::eval
