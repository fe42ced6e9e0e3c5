// The optimal team costs of the learner's evaluation tasks, solved once and cached in a file.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/paths/shortest_paths.h"

namespace skylane::learner {

struct OptimalEval {
  std::vector<int> cost;  // kUnsolvedCost (-1) when not solved
  double median_ms = 0.0;
  int solved = 0;
};

// Solves every task (time limit per task), or reads the costs from `cache_file` when it holds
// as many tasks; writes the cache atomically after solving.
OptimalEval SolveOptimal(const std::shared_ptr<const ShortestPaths>& paths,
                         const std::vector<Task>& tasks, const WorldConfig& world,
                         const std::filesystem::path& cache_file, double time_limit_ms);

}  // namespace skylane::learner
