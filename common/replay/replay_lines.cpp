#include "common/replay/replay_lines.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/drp/drp_rules.h"
#include "common/lifelong/lifelong_rules.h"

namespace skylane {

using nlohmann::json;

std::string ReplayHeaderLine(const ReplayHeader& header, const std::string& extra_json_fields) {
  if (!header.graph) throw std::invalid_argument("replay header without a graph");
  const Graph& g = *header.graph;
  json nodes = json::array(), edges = json::array();
  for (const Node& n : g.nodes()) nodes.push_back({n.x, n.y});
  for (const Edge& e : g.edges()) edges.push_back({e.u, e.v, e.cost, e.steps});
  json h{{"format", kReplayFormat},
         {"map", header.map},
         {"map_hash", MapHash(g)},
         {"rules", ToString(header.world.rules)},
         {"vanish_at_goal", header.world.vanish_at_goal},
         {"on_collision", ToString(header.world.on_collision)},
         {"max_steps", header.world.max_steps},
         {"seed", header.seed},
         {"policy", header.policy},
         {"version", header.version},
         {"step_length", g.step_length()},
         {"nodes", nodes},
         {"edges", edges}};
  if (header.world.rules == RuleSetKind::kDrp) {  // keys sort: a skylane header is unchanged
    const DrpConfig& d = header.drp;
    h["drp_collision"] = ToString(d.collision);
    h["drp_speed"] = d.speed;
    h["drp_rewards"] = {{"goal", d.rewards.goal},
                        {"collision", d.rewards.collision},
                        {"wait", d.rewards.wait},
                        {"move", d.rewards.move}};
  }
  if (header.lifelong) {  // keys sort: a one-shot header is unchanged
    h["mode"] = "lifelong";
    h["assigner"] = header.assigner;
    h["collisions"] = header.collisions;
  }
  // Names may come from a client (a room's map): invalid UTF-8 becomes U+FFFD, never a throw.
  std::string line = h.dump(-1, ' ', false, json::error_handler_t::replace);
  if (!extra_json_fields.empty()) line.insert(line.size() - 1, "," + extra_json_fields);
  return line;
}

namespace {

json OrderEvents(const std::vector<OrderEvent>& events) {
  json out = json::array();
  for (const OrderEvent& e : events) out.push_back({ToString(e.kind), e.order, e.drone, e.node});
  return out;
}

}  // namespace

std::string ReplayEpisodeLine(int64_t episode, const Task& task) {
  return json{{"episode", episode}, {"starts", task.starts}, {"goals", task.goals}}.dump();
}

std::string ReplayEpisodeLine(int64_t episode, const World& world) {
  const LifelongRules* l = LifelongOf(world);
  if (l == nullptr) return ReplayEpisodeLine(episode, world.task());
  json orders = json::array();
  for (const Order& o : l->orders()) orders.push_back({o.arrival, o.pickup, o.dropoff, o.deadline});
  return json{{"episode", episode},
              {"starts", world.task().starts},
              {"goals", world.task().goals},
              {"orders", orders},
              {"start_orders", OrderEvents(l->events())}}
      .dump();
}

std::string ReplayStepLine(const World& world, const std::vector<NodeId>& actions,
                           const StepResult& result) {
  json drones = json::array(), events = json::array();
  for (const DroneState& d : world.drones()) {
    drones.push_back(
        {d.pos.node, d.pos.next, d.pos.progress, d.pos.edge_steps, static_cast<int>(d.status)});
  }
  for (const Event& e : result.events) {
    events.push_back({ToString(e.type), e.drone, e.other, e.node, e.node2});
  }
  json step{{"t", result.step},
            {"actions", actions},
            {"drones", drones},
            {"events", events},
            {"team_reward", result.team_reward}};
  if (const DrpEpisode* drp = DrpEpisodeOf(world)) {
    json points = json::array();
    for (const DrpDrone& d : drp->drones()) {
      points.push_back({d.x, d.y, d.at, d.start, d.target, d.reached, d.done});
    }
    step["drp"] = points;
  }
  if (const LifelongRules* l = LifelongOf(world)) step["orders"] = OrderEvents(l->events());
  return step.dump();
}

std::string ReplayEndLine(const World& world, bool aborted) {
  json end{{"end", true},
           {"terminated", world.terminated()},
           {"truncated", world.truncated()},
           {"team_cost", world.team_cost()}};
  if (aborted) end["aborted"] = true;
  return end.dump();
}

}  // namespace skylane
