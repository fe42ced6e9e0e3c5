#include "common/learn/shield_simulation.h"

namespace skylane {

namespace {
// The simulated world's step limit: the largest a World takes (its episodes never end by it; an
// observation past it is not looked ahead from).
constexpr int kMaxShieldWorldSteps = 10000000;
}  // namespace

ShieldSimulation::ShieldSimulation(const SearchPolicy& search, int horizon)
    : horizon_(horizon),
      world_(search.paths().graph_ptr(),
             [&] {
               WorldConfig wc;
               wc.vanish_at_goal = search.config().vanish_at_goal;
               wc.max_steps = kMaxShieldWorldSteps;
               return wc;
             }()),
      search_(search) {}

bool ShieldSimulation::Safe(const Observation& obs, const std::vector<NodeId>& first) {
  if (obs.step >= kMaxShieldWorldSteps - horizon_) return false;
  World& w = world_;
  w.Reset(std::vector<DroneState>(obs.drones.begin(), obs.drones.end()), obs.step);
  std::vector<NodeId> joint(obs.drones.size());
  for (int t = 0; t < horizon_ && !w.done(); ++t) {
    for (int i = 0; i < w.NumDrones(); ++i) {
      joint[i] = t == 0 && first[i] != kNoNode ? first[i] : search_.Act(Observe(w, i));
    }
    if (w.Step(joint).collisions > 0) return false;
  }
  return true;
}

}  // namespace skylane
