// The policy formats a drone understands: the search module's and the frozen DQN's.
#pragma once

#include "common/policy/policy_registry.h"

namespace skylane {

// Every format skylane-drone understands: kSearchPolicyFormat and kDqnWeightsFormat
// ("skylane.dqn.v1", the learner's frozen DqnPolicy). A new format is one Register call here.
void RegisterBuiltinPolicies(PolicyRegistry& registry);

}  // namespace skylane
