// A policy that replays a precomputed timed path (for example an OptimalSolver plan) in a World.
#pragma once

#include <string>
#include <utility>

#include "common/paths/path_checker.h"
#include "common/policy/policy.h"

namespace skylane {

class PlanPolicy : public Policy {
 public:
  explicit PlanPolicy(TimedPath path = {}) : path_(std::move(path)) {}
  void SetPath(TimedPath path) { path_ = std::move(path); }
  // The node that makes the drone go from states[t] to states[t+1] (t = obs.step).
  NodeId Act(const Observation& obs) override {
    const size_t t = static_cast<size_t>(obs.step);
    if (t + 1 >= path_.states.size()) return obs.me().pos.node;
    const Position& next = path_.states[t + 1];
    return next.OnEdge() ? next.next : next.node;
  }
  std::string name() const override { return "plan"; }

 private:
  TimedPath path_;
};

}  // namespace skylane
