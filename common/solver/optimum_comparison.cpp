#include "common/solver/optimum_comparison.h"

namespace skylane {

void OptimumComparison::Add(const EpisodeStats& method, int optimal_cost) {
  ++tasks_;
  if (optimal_cost < 0) return;
  ++solved_;
  optimal_sum_ += optimal_cost;
  if (!method.AllArrived()) return;
  ++compared_;
  compared_method_sum_ += method.team_cost;
  compared_optimal_sum_ += optimal_cost;
}

std::optional<double> OptimumComparison::CostRatio() const {
  if (compared_ == 0 || compared_optimal_sum_ == 0) return std::nullopt;
  return static_cast<double>(compared_method_sum_) / static_cast<double>(compared_optimal_sum_);
}

std::optional<double> OptimumComparison::MeanOptimalCostSolved() const {
  if (solved_ == 0) return std::nullopt;
  return static_cast<double>(optimal_sum_) / solved_;
}

std::optional<double> OptimumComparison::MeanOptimalCostCompared() const {
  if (compared_ == 0) return std::nullopt;
  return static_cast<double>(compared_optimal_sum_) / compared_;
}

}  // namespace skylane
