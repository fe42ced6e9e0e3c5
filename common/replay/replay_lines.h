// The JSON lines of a skylane.replay.v1 file, one function per kind of line (docs/REPLAY.md):
// what the replay writer writes and what the server's observer stream sends.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/replay/replay.h"

namespace skylane {

// The header line (map, hash, rules, world configuration, seed, policy, version, nodes, edges).
// A DRP world's header adds drp_collision, drp_speed and drp_rewards.
// `header.graph` must be set; `extra_json_fields`, when not empty, is inserted as more fields
// (e.g. `"room":"a","live":true`, already valid JSON object members).
std::string ReplayHeaderLine(const ReplayHeader& header, const std::string& extra_json_fields = "");
std::string ReplayEpisodeLine(int64_t episode, const Task& task);
// The episode line of a world just reset: in lifelong mode it also carries the episode's orders
// and what happened to them at reset.
std::string ReplayEpisodeLine(int64_t episode, const World& world);
// After world.Step(actions) returned `result`.
std::string ReplayStepLine(const World& world, const std::vector<NodeId>& actions,
                           const StepResult& result);
// `aborted`: the episode was cut before the world was done (the line says "aborted": true).
std::string ReplayEndLine(const World& world, bool aborted = false);

}  // namespace skylane
