// Scenario files: fixed task lists for evaluation ({"map": ..., "episodes": [{starts, goals}]}).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/task.h"

namespace skylane {

// A scenario file larger than this is refused before it is read.
constexpr uint64_t kMaxScenarioFileBytes = uint64_t{64} << 20;

struct Scenario {
  std::string map;  // name of the map the tasks were written for ("" = any map)
  std::vector<Task> episodes;
};

// Throws std::runtime_error naming the file, episode and field: "map" must be a string, node ids
// integers in [0, kMaxNodes), nesting at most kMaxJsonDepth. When num_nodes > 0 every task is
// validated against a map of that size.
Scenario LoadScenario(const std::string& path, int num_nodes = 0);
Scenario ParseScenario(const std::string& text, const std::string& source, int num_nodes = 0);
std::string SerializeScenario(const Scenario& scenario);

}  // namespace skylane
