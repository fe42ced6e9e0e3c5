#include "common/replay/replay_writer.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace skylane {

using nlohmann::json;

ReplayWriter::ReplayWriter(const std::string& path, const ReplayHeader& header)
    : path_(path), out_(path, std::ios::trunc) {
  if (!out_) throw std::runtime_error(path + ": cannot write the replay file");
  if (!header.graph) throw std::invalid_argument("ReplayWriter: header without a graph");
  const Graph& g = *header.graph;
  json nodes = json::array(), edges = json::array();
  for (const Node& n : g.nodes()) nodes.push_back({n.x, n.y});
  for (const Edge& e : g.edges()) edges.push_back({e.u, e.v, e.cost, e.steps});
  const json h{{"format", kReplayFormat},
               {"map", header.map},
               {"map_hash", MapHash(g)},
               {"rules", header.rules},
               {"vanish_at_goal", header.world.vanish_at_goal},
               {"on_collision", ToString(header.world.on_collision)},
               {"max_steps", header.world.max_steps},
               {"seed", header.seed},
               {"policy", header.policy},
               {"version", header.version},
               {"step_length", g.step_length()},
               {"nodes", nodes},
               {"edges", edges}};
  out_ << h.dump() << '\n';
  Check();
}

void ReplayWriter::BeginEpisode(int64_t episode, const Task& task) {
  out_ << json{{"episode", episode}, {"starts", task.starts}, {"goals", task.goals}}.dump() << '\n';
}

void ReplayWriter::Step(const World& world, const std::vector<NodeId>& actions,
                        const StepResult& result) {
  json drones = json::array(), events = json::array();
  for (const DroneState& d : world.drones()) {
    drones.push_back(
        {d.pos.node, d.pos.next, d.pos.progress, d.pos.edge_steps, static_cast<int>(d.status)});
  }
  for (const Event& e : result.events) {
    events.push_back({ToString(e.type), e.drone, e.other, e.node, e.node2});
  }
  out_ << json{{"t", result.step},
               {"actions", actions},
               {"drones", drones},
               {"events", events},
               {"team_reward", result.team_reward}}
              .dump()
       << '\n';
}

void ReplayWriter::EndEpisode(const World& world) {
  out_ << json{{"end", true},
               {"terminated", world.terminated()},
               {"truncated", world.truncated()},
               {"team_cost", world.team_cost()}}
              .dump()
       << '\n';
  ++episodes_;
  Check();
}

void ReplayWriter::Close() {
  out_.close();
  Check();
}

void ReplayWriter::Check() {
  if (!out_.good() && out_.is_open()) throw std::runtime_error(path_ + ": write failed");
}

}  // namespace skylane
