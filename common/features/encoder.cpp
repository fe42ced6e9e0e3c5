#include "common/features/encoder.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "common/core/rules.h"

namespace skylane {

ActionMask ParseActionMask(const std::string& text) {
  if (text == "none") return ActionMask::kNone;
  if (text == "neighbors") return ActionMask::kNeighbors;
  if (text == "unblocked") return ActionMask::kUnblocked;
  throw std::invalid_argument("unknown action mask '" + text +
                              "' (expected none, neighbors or unblocked)");
}

const char* ToString(ActionMask m) {
  switch (m) {
    case ActionMask::kNone:
      return "none";
    case ActionMask::kNeighbors:
      return "neighbors";
    case ActionMask::kUnblocked:
      return "unblocked";
  }
  return "?";
}

Encoder::Encoder(std::shared_ptr<const SearchPolicy> search, ActionMask mask, bool search_hint,
                 int drone_blocks)
    : search_(std::move(search)), mask_(mask) {
  if (!search_) throw std::invalid_argument("Encoder: null search policy");
  if (drone_blocks < 0 || drone_blocks > kMaxDroneBlocks) {
    throw std::invalid_argument("Encoder: drone blocks " + std::to_string(drone_blocks) +
                                " outside 0.." + std::to_string(kMaxDroneBlocks));
  }
  layout_.num_nodes = search_->paths().graph().NumNodes();
  layout_.search_hint = search_hint;
  layout_.drone_blocks = drone_blocks;
}

void Encoder::AddPosition(const Observation& obs, DroneId j, int offset,
                          std::map<int, double>* acc) const {
  const DroneState& d = obs.drones[j];
  if (!d.pos.OnEdge()) {
    (*acc)[offset + d.pos.node] += 1.0;
    return;
  }
  const double f = static_cast<double>(d.pos.progress) / std::max(1, d.pos.edge_steps);
  (*acc)[offset + d.pos.node] += 1.0 - f;
  (*acc)[offset + d.pos.next] += f;
}

void Encoder::Encode(const Observation& obs, SparseVector* tau, std::vector<int>* valid,
                     std::vector<double>* coll_out) const {
  const int n = layout_.num_nodes;
  const DroneState& me = obs.me();
  std::vector<double> coll = search_->Coll(obs);
  tau->Clear();
  for (int v = 0; v < n; ++v) {
    const double x = coll[v] + 1.0;
    if (x != 0.0) tau->Add(layout_.coll() + v, static_cast<SparseScalar>(x));
  }
  tau->Add(layout_.start() + me.start, 1.0f);
  tau->Add(layout_.goal() + me.goal, 1.0f);
  std::vector<int> task_cells;
  for (const DroneState& d : obs.drones) {
    if (d.Active()) task_cells.push_back(layout_.tasks() + d.start * n + d.goal);
  }
  std::sort(task_cells.begin(), task_cells.end());
  for (size_t i = 0; i < task_cells.size();) {
    size_t j = i;
    while (j < task_cells.size() && task_cells[j] == task_cells[i]) ++j;
    tau->Add(task_cells[i], static_cast<SparseScalar>(j - i));
    i = j;
  }
  std::map<int, double> pos;
  if (OnMap(me)) AddPosition(obs, obs.self, layout_.self(), &pos);
  for (int j = 0; j < static_cast<int>(obs.drones.size()); ++j) {
    if (j != obs.self && OnMap(obs.drones[j])) AddPosition(obs, j, layout_.others(), &pos);
  }
  for (const auto& [i, x] : pos) {
    if (x != 0.0) tau->Add(i, static_cast<SparseScalar>(x));
  }
  NodeId hint = kNoNode;
  if (layout_.search_hint && me.Active()) {
    hint = me.pos.OnEdge() ? me.pos.next : search_->JointActions(obs)[obs.self];
    if (hint >= 0 && hint < n) tau->Add(layout_.hint() + hint, 1.0f);
  }
  const int nd = static_cast<int>(obs.drones.size());
  for (int k = 0; k < layout_.drone_blocks && k + 1 < nd; ++k) {
    const DroneId j = (obs.self + 1 + k) % nd;
    const DroneState& d = obs.drones[j];
    if (!OnMap(d)) continue;
    std::map<int, double> at;  // ascending indices: position block, then goal block
    AddPosition(obs, j, layout_.drone_position(k), &at);
    at[layout_.drone_goal(k) + d.goal] += 1.0;
    for (const auto& [i, x] : at) {
      if (x != 0.0) tau->Add(i, static_cast<SparseScalar>(x));
    }
  }

  if (valid) {
    valid->clear();
    if (mask_ != ActionMask::kNone) {
      LegalActions(search_->paths().graph(), me, valid);  // ascending
      if (mask_ == ActionMask::kUnblocked && !me.pos.OnEdge()) {
        // Also drop the neighbours coll(V) marks blocked, unless the search module picks one.
        const NodeId u = me.pos.node;
        std::erase_if(*valid, [&](NodeId a) { return a != u && a != hint && coll[a] <= -1.0; });
      }
    }
  }
  if (coll_out) *coll_out = std::move(coll);
}

}  // namespace skylane
