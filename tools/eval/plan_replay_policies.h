// The part the plan-then-replay policies share (planner, bounded CBS): one PlanPolicy per drone,
// the count of tasks left without a plan, and the per-task planning times.
#pragma once

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/core/stats.h"
#include "common/paths/path_checker.h"
#include "common/policy/plan_policy.h"
#include "policy_registry.h"

namespace skylane::eval {

inline double Max(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

class PlanReplayPolicies : public EpisodePolicies {
 public:
  Policy* ForDrone(DroneId d) override { return &drones_.at(d); }

 protected:
  // Starts a task planned in `ms` wall / `cpu_ms` CPU time: the drones fly `paths` when it was
  // solved; otherwise it counts as unsolved and the episode fails (returns false).
  bool Start(const Task& task, bool solved, const std::vector<TimedPath>& paths, double ms,
             double cpu_ms) {
    ms_.push_back(ms);
    cpu_ms_.push_back(cpu_ms);
    drones_.assign(task.NumDrones(), PlanPolicy{});
    if (!solved) {
      ++unsolved_;
      return false;
    }
    for (int i = 0; i < task.NumDrones(); ++i) drones_[i].SetPath(paths[i]);
    return true;
  }
  // "solver_unsolved" and the median and largest wall / CPU time per task, as
  // <prefix>median_ms, <prefix>max_ms, <prefix>median_cpu_ms, <prefix>max_cpu_ms.
  void AddPlanStats(nlohmann::json& out, const std::string& prefix) const {
    out["solver_unsolved"] = unsolved_;
    out[prefix + "median_ms"] = Median(ms_);
    out[prefix + "max_ms"] = Max(ms_);
    out[prefix + "median_cpu_ms"] = Median(cpu_ms_);
    out[prefix + "max_cpu_ms"] = Max(cpu_ms_);
  }

 private:
  std::vector<PlanPolicy> drones_;
  std::vector<double> ms_, cpu_ms_;
  int unsolved_ = 0;
};

}  // namespace skylane::eval
