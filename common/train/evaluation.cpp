#include "common/train/evaluation.h"

namespace skylane {

EvalMetrics Evaluate(const ShortestPaths& paths, const WorldConfig& world,
                     std::span<const Task> tasks, std::span<Policy* const> policies) {
  World w(paths.graph_ptr(), world);
  MetricsAccumulator acc;
  for (const Task& t : tasks) acc.Add(RunEpisode(w, t, policies));
  return acc.Summary();
}

}  // namespace skylane
