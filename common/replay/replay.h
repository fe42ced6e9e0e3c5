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
#include "common/drp/drp_episode.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/lifelong/order.h"

namespace skylane {

constexpr const char* kReplayFormat = "skylane.replay.v1";

struct ReplayHeader {
  std::string map;                // the map's name
  std::string map_hash;           // MapHash of the graph below
  std::string rules = "skylane";  // as read; a writer writes ToString(world.rules)
  WorldConfig world;
  DrpConfig drp;  // DRP worlds only: speed, collision mode, reward table (time limit = max_steps)
  // Lifelong episodes (docs/LIFELONG.md): "mode": "lifelong" with the assignment rule and whether
  // collisions were on; each episode line carries its orders.
  bool lifelong = false;
  std::string assigner = "nearest";
  bool collisions = true;
  uint64_t seed = 0;
  std::string policy;
  std::string version;  // skylane's version that wrote the file
  std::shared_ptr<const Graph> graph;
};

// A DRP drone as a DRP world left it after a step (DrpEpisode's DrpDrone): its continuous point
// and the state the DRP rules step from.
struct ReplayDrpDrone {
  double x = 0.0;
  double y = 0.0;
  NodeId at = kNoNode;      // the node it is at, kNoNode between nodes
  NodeId start = kNoNode;   // the node of its last arrival
  NodeId target = kNoNode;  // the node it last flew toward
  bool reached = false;     // pinned at its goal
  bool done = false;        // the per-drone done flag
  bool operator==(const ReplayDrpDrone&) const = default;
};

// One step as the world left it: the joint action sent, every drone afterwards, the events.
struct ReplayStep {
  int t = 0;  // 1 after the first step
  std::vector<NodeId> actions;
  std::vector<DroneState> drones;
  std::vector<Event> events;
  double team_reward = 0.0;
  std::vector<ReplayDrpDrone> drp;  // DRP worlds only: every drone's DRP state, else empty
  std::vector<OrderEvent> orders;   // lifelong episodes: what happened to orders in this step
};

struct ReplayEpisode {
  int64_t episode = 0;  // the episode's index in its run (task k of seed)
  Task task;
  std::vector<Order> orders;             // lifelong episodes: every order of the episode
  std::vector<OrderEvent> start_orders;  // lifelong: assigned at reset (orders of step 0)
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

// Sets the header's rules from a world: its configuration and, in a DRP world, its DRP options;
// in lifelong mode, the mode, the assignment rule and the collision switch.
void SetHeaderWorld(const World& world, ReplayHeader* header);

// A DRP drone's recorded state.
ReplayDrpDrone ToReplay(const DrpDrone& d);

// FNV-1a (64 bit) over the graph's step length, nodes (x, y) and edges (u, v, cost, steps), as
// 16 hex digits: two files of the same map carry the same hash.
std::string MapHash(const Graph& graph);

}  // namespace skylane
