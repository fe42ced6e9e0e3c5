#include "common/core/task.h"

#include <stdexcept>

#include "common/core/rng.h"

namespace skylane {

Task GenerateTask(int num_nodes, int num_drones, uint64_t seed, uint64_t episode) {
  if (num_drones < 0 || num_nodes < 2 || num_drones > num_nodes) {
    throw std::invalid_argument("cannot draw " + std::to_string(num_drones) +
                                " drones with distinct starts and goals on " +
                                std::to_string(num_nodes) + " nodes");
  }
  Rng rng(MixSeed(seed, episode));
  Task task;
  std::vector<NodeId> pool(num_nodes);
  for (int i = 0; i < num_nodes; ++i) pool[i] = i;
  // Partial Fisher-Yates for distinct starts.
  for (int i = 0; i < num_drones; ++i) {
    const int j = i + static_cast<int>(rng.Uniform(num_nodes - i));
    std::swap(pool[i], pool[j]);
    task.starts.push_back(pool[i]);
  }
  // Distinct goals, goal != own start: redraw (bounded; a derangement-like fix-up at the end).
  for (int i = 0; i < num_nodes; ++i) pool[i] = i;
  for (int d = 0; d < num_drones; ++d) {
    int remaining = num_nodes - d;
    int j = d + static_cast<int>(rng.Uniform(remaining));
    if (pool[j] == task.starts[d]) {
      if (remaining == 1) {
        // Only our own start is left: swap goals with an earlier drone.
        const int other = static_cast<int>(rng.Uniform(d));
        task.goals.push_back(task.goals[other]);
        task.goals[other] = pool[j];
        std::swap(pool[d], pool[j]);
        continue;
      }
      // Draw among the others.
      std::swap(pool[j], pool[num_nodes - 1]);
      j = d + static_cast<int>(rng.Uniform(remaining - 1));
    }
    std::swap(pool[d], pool[j]);
    task.goals.push_back(pool[d]);
  }
  return task;
}

std::string ValidateTask(const Task& task, int num_nodes) {
  if (task.starts.size() != task.goals.size()) {
    return "task has " + std::to_string(task.starts.size()) + " starts but " +
           std::to_string(task.goals.size()) + " goals";
  }
  std::vector<char> s(num_nodes, 0), g(num_nodes, 0);
  for (size_t i = 0; i < task.starts.size(); ++i) {
    const NodeId a = task.starts[i], b = task.goals[i];
    const std::string who = "drone " + std::to_string(i);
    if (a < 0 || a >= num_nodes) return who + ": start " + std::to_string(a) + " is not a node";
    if (b < 0 || b >= num_nodes) return who + ": goal " + std::to_string(b) + " is not a node";
    if (a == b) return who + ": start and goal are both " + std::to_string(a);
    if (s[a]++) return who + ": start " + std::to_string(a) + " is shared with another drone";
    if (g[b]++) return who + ": goal " + std::to_string(b) + " is shared with another drone";
  }
  return "";
}

}  // namespace skylane
