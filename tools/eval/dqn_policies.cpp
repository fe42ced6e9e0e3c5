// Registers --policy dqn --weights FILE: a frozen greedy DQN (skylane-learner's saved weights).
#include "common/learn/dqn_policy.h"
#include "policy_registry.h"

namespace skylane::eval {

namespace {
std::string g_weights;
}  // namespace

// The value of --weights, for other policies that fly a frozen DQN (best-response --others dqn).
const std::string& DqnWeightsFlag() { return g_weights; }

namespace {

void AddDqnOptions(CLI::App& app) {
  app.add_option("--weights", g_weights, "dqn: weights file written by skylane-learner");
}

std::unique_ptr<EpisodePolicies> MakeDqn(const PolicyContext& ctx) {
  if (g_weights.empty()) throw std::runtime_error("--policy dqn needs --weights FILE");
  return std::make_unique<SharedPolicy>(
      std::make_unique<DqnPolicy>(ReadWeightsFile(g_weights), ctx.paths, g_weights));
}

const bool kRegistered = RegisterPolicy(
    {"dqn", "a frozen greedy DQN from --weights FILE (skylane-learner)", AddDqnOptions, MakeDqn});

}  // namespace
}  // namespace skylane::eval
