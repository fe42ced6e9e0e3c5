#include "common/learn/dqn_format.h"

#include <memory>

#include "common/learn/dqn.h"
#include "common/learn/dqn_policy.h"

namespace skylane {

void RegisterBuiltinPolicies(PolicyRegistry& registry) {
  RegisterSearchPolicies(registry);
  // The learner's frozen greedy Q-network: bytes = SerializeNetwork(...).
  registry.Register(kDqnWeightsFormat, [](const std::string& bytes, const PolicyContext& ctx) {
    return std::make_unique<DqnPolicy>(bytes, ctx.paths, "policy update");
  });
}

}  // namespace skylane
