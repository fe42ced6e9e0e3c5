#include "common/core/rules.h"

namespace skylane {

void LegalActions(const Graph& graph, const DroneState& drone, std::vector<NodeId>* out) {
  out->clear();
  if (!drone.Active() || !graph.ValidNode(drone.pos.node)) return;
  if (drone.pos.OnEdge()) {
    if (graph.ValidNode(drone.pos.next)) out->push_back(drone.pos.next);
    return;
  }
  const NodeId u = drone.pos.node;
  bool placed = false;  // Neighbors() is sorted by id: insert u in order
  for (const Neighbor& nb : graph.Neighbors(u)) {
    if (!placed && u < nb.node) {
      out->push_back(u);
      placed = true;
    }
    out->push_back(nb.node);
  }
  if (!placed) out->push_back(u);
}

std::vector<NodeId> LegalActions(const Graph& graph, const DroneState& drone) {
  std::vector<NodeId> out;
  LegalActions(graph, drone, &out);
  return out;
}

void LegalActions(const World& world, DroneId i, std::vector<NodeId>* out) {
  world.LegalActions(i, out);
}

std::vector<bool> LegalActionMask(const Graph& graph, const DroneState& drone) {
  std::vector<bool> mask(graph.NumNodes(), false);
  std::vector<NodeId> legal;
  LegalActions(graph, drone, &legal);
  for (NodeId a : legal) mask[a] = true;
  return mask;
}

bool IsLegalAction(const Graph& graph, const DroneState& drone, NodeId action) {
  if (!drone.Active() || !graph.ValidNode(action)) return false;
  if (drone.pos.OnEdge()) return action == drone.pos.next;
  return action == drone.pos.node || graph.Adjacent(drone.pos.node, action);
}

NodeId IdleAction(const DroneState& drone) {
  return drone.Active() && drone.pos.OnEdge() ? drone.pos.next : drone.pos.node;
}

NodeId AppliedAction(const Graph& graph, const DroneState& drone, NodeId requested) {
  if (!drone.Active()) return drone.pos.node;
  if (drone.pos.OnEdge()) return drone.pos.next;
  return IsLegalAction(graph, drone, requested) ? requested : drone.pos.node;
}

bool OccupiesNode(const DroneState& drone, NodeId n, bool vanish_at_goal) {
  if (drone.pos.OnEdge() || drone.pos.node != n) return false;
  if (drone.status == DroneStatus::kActive) return true;
  if (drone.status == DroneStatus::kArrived) return !vanish_at_goal;
  return false;  // a crashed drone ends the episode (end_episode) or is removed (remove_drones)
}

}  // namespace skylane
