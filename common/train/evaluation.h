// Greedy evaluation of trained (or any) per-drone policies on a fixed list of tasks.
#pragma once

#include <span>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/policy/policy.h"

namespace skylane {

// Greedy evaluation of per-drone policies on `tasks` (every drone's policy from `policies`).
EvalMetrics Evaluate(const ShortestPaths& paths, const WorldConfig& world,
                     std::span<const Task> tasks, std::span<Policy* const> policies);
}  // namespace skylane
