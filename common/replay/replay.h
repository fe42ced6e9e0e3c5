// A replay: the map, the rules and every step of recorded episodes (positions, statuses, actions,
// events), as read from or written to a skylane.replay.v1 file (docs/REPLAY.md).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/graph.h"
#include "common/core/task.h"
#include "common/core/world.h"

namespace skylane {

constexpr const char* kReplayFormat = "skylane.replay.v1";

struct ReplayHeader {
  std::string map;       // the map's name
  std::string map_hash;  // MapHash of the graph below
  std::string rules = "skylane";
  WorldConfig world;
  uint64_t seed = 0;
  std::string policy;
  std::string version;  // skylane's version that wrote the file
  std::shared_ptr<const Graph> graph;
};

// One step as the world left it: the joint action sent, every drone afterwards, the events.
struct ReplayStep {
  int t = 0;  // 1 after the first step
  std::vector<NodeId> actions;
  std::vector<DroneState> drones;
  std::vector<Event> events;
  double team_reward = 0.0;
};

struct ReplayEpisode {
  int64_t episode = 0;  // the episode's index in its run (task k of seed)
  Task task;
  std::vector<ReplayStep> steps;
  bool terminated = false;
  bool truncated = false;
  bool aborted = false;  // cut before the world was done (a room closing, a trainer's limit)
  int team_cost = 0;
};

struct Replay {
  ReplayHeader header;
  std::vector<ReplayEpisode> episodes;
};

// Why a skylane.replay.v1 file cannot hold a world of `config` (empty when it can): the format
// records skylane-rules worlds only; a DRP world (RuleSet::kDrp) is refused, never written wrong.
std::string ReplayUnsupported(const WorldConfig& config);

// FNV-1a (64 bit) over the graph's step length, nodes (x, y) and edges (u, v, cost, steps), as
// 16 hex digits: two files of the same map carry the same hash.
std::string MapHash(const Graph& graph);

}  // namespace skylane
