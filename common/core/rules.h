// The rules a drone's choice depends on, in one place: its legal actions, its idle action, what
// the world does with a requested action, and whether it occupies (blocks) a node.
#pragma once

#include <vector>

#include "common/core/graph.h"
#include "common/core/types.h"
#include "common/core/world.h"

namespace skylane {

// The actions a drone may choose, ascending by node id: AT a node, the node itself (wait) and
// its neighbours; ON an edge, only the edge's far end (the world flies it on whatever is sent);
// not active (arrived or crashed), none.
void LegalActions(const Graph& graph, const DroneState& drone, std::vector<NodeId>* out);
std::vector<NodeId> LegalActions(const Graph& graph, const DroneState& drone);
// The actions drone i may choose in `world` under its rule set: under DRP rules the DRP
// environment's available actions (its node and neighbours, the edge's end, or its goal once
// reached), otherwise the list above.
void LegalActions(const World& world, DroneId i, std::vector<NodeId>* out);
// The same set as a mask over every node id (what the wire's Observation.action_mask carries).
std::vector<bool> LegalActionMask(const Graph& graph, const DroneState& drone);
bool IsLegalAction(const Graph& graph, const DroneState& drone, NodeId action);

// The action that changes nothing a drone controls: wait at its node, keep flying on its edge.
// Also the action sent for drones that are not active.
NodeId IdleAction(const DroneState& drone);

// The target the world actually flies for a requested action: the request when it is legal, the
// far end on an edge, otherwise (not a neighbour, out of range) the drone's node: it waits.
NodeId AppliedAction(const Graph& graph, const DroneState& drone, NodeId requested);

// True when a drone blocks node n: active and AT n, or arrived at n when arrived drones stay
// (vanish_at_goal false). Drones on an edge and crashed drones block no node.
bool OccupiesNode(const DroneState& drone, NodeId n, bool vanish_at_goal);

}  // namespace skylane
