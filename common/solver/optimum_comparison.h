// A method's team cost against the optimal solver's on the same tasks: the one place the cost
// ratio is computed (skylane-eval --compare-optimal, skylane-learner's summary, benchmarks).
#pragma once

#include <cstdint>
#include <optional>

#include "common/policy/episode_runner.h"

namespace skylane {

// Marks a task the optimal solver did not solve.
constexpr int kUnsolvedCost = -1;

class OptimumComparison {
 public:
  // One task: the method's episode and the optimal team cost (kUnsolvedCost when not solved).
  // A task counts in the ratio when the solver solved it and every drone of the method arrived.
  void Add(const EpisodeStats& method, int optimal_cost);

  int tasks() const { return tasks_; }
  int solved() const { return solved_; }      // tasks the solver solved
  int compared() const { return compared_; }  // tasks in the ratio
  // Σ method cost / Σ optimal cost over the compared tasks; empty when none compares.
  std::optional<double> CostRatio() const;
  // Mean optimal cost over every solved task / over the compared tasks only; empty when none.
  std::optional<double> MeanOptimalCostSolved() const;
  std::optional<double> MeanOptimalCostCompared() const;

 private:
  int tasks_ = 0;
  int solved_ = 0;
  int compared_ = 0;
  int64_t optimal_sum_ = 0;           // over solved tasks
  int64_t compared_method_sum_ = 0;   // over compared tasks
  int64_t compared_optimal_sum_ = 0;  // over compared tasks
};

}  // namespace skylane
