// A task: where each drone of an episode starts and where it must go; seeded task generation.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/types.h"

namespace skylane {

struct Task {
  std::vector<NodeId> starts;
  std::vector<NodeId> goals;
  int NumDrones() const { return static_cast<int>(starts.size()); }
  bool operator==(const Task&) const = default;
};

// Episode `episode` of a run seeded with `seed`: distinct starts, distinct goals, start != goal
// for each drone. Reproducible from (seed, episode) alone, on every platform. Throws
// std::invalid_argument unless 0 <= num_drones <= num_nodes and num_nodes >= 2.
Task GenerateTask(int num_nodes, int num_drones, uint64_t seed, uint64_t episode);

// Empty string when the task is valid for a graph of `num_nodes` nodes, otherwise the reason.
std::string ValidateTask(const Task& task, int num_nodes);

}  // namespace skylane
