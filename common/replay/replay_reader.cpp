#include "common/replay/replay_reader.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "common/core/file_read.h"

namespace skylane {

using nlohmann::json;

namespace {

constexpr int kMaxDepth = 8;  // a replay line nests 3 deep; refuse anything deeper before parsing

class LineReader {
 public:
  LineReader(std::string what, const ReplayLimits& limits) : what_(std::move(what)), lim_(limits) {}

  [[noreturn]] void Fail(const std::string& msg) const {
    throw std::runtime_error(what_ + ":" + std::to_string(line_) + ": " + msg);
  }

  json Parse(const std::string& text, int line) {
    line_ = line;
    int depth = 0;
    bool in_string = false, escape = false;
    for (char c : text) {
      if (in_string) {
        if (escape)
          escape = false;
        else if (c == '\\')
          escape = true;
        else if (c == '"')
          in_string = false;
      } else if (c == '"') {
        in_string = true;
      } else if (c == '[' || c == '{') {
        if (++depth > kMaxDepth) Fail("nested deeper than " + std::to_string(kMaxDepth));
      } else if (c == ']' || c == '}') {
        --depth;
      }
    }
    try {
      json j = json::parse(text);
      if (!j.is_object()) Fail("a line must be a JSON object");
      return j;
    } catch (const json::exception& e) {
      Fail(std::string("not JSON (") + e.what() + ")");
    }
  }

  const json& Field(const json& j, const char* key) const {
    const auto it = j.find(key);
    if (it == j.end()) Fail(std::string("missing field '") + key + "'");
    return *it;
  }
  int64_t Int(const json& v, const char* key, int64_t lo, int64_t hi) const {
    if (!v.is_number_integer()) Fail(std::string("'") + key + "' must be an integer");
    if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi)) {
      Fail(std::string("'") + key + "' out of range [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]");
    }
    const int64_t x = v.get<int64_t>();
    if (x < lo || x > hi) {
      Fail(std::string("'") + key + "' = " + std::to_string(x) + " out of range [" +
           std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return x;
  }
  double Real(const json& v, const char* key) const {
    if (!v.is_number()) Fail(std::string("'") + key + "' must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) Fail(std::string("'") + key + "' must be finite");
    return x;
  }
  bool Bool(const json& v, const char* key) const {
    if (!v.is_boolean()) Fail(std::string("'") + key + "' must be true or false");
    return v.get<bool>();
  }
  std::string Str(const json& v, const char* key) const {
    if (!v.is_string()) Fail(std::string("'") + key + "' must be a string");
    return v.get<std::string>();
  }
  const json& Array(const json& v, const char* key, size_t max) const {
    if (!v.is_array()) Fail(std::string("'") + key + "' must be an array");
    if (v.size() > max) Fail(std::string("'") + key + "' has more than " + std::to_string(max));
    return v;
  }
  const ReplayLimits& limits() const { return lim_; }

 private:
  std::string what_;
  ReplayLimits lim_;
  int line_ = 0;
};

OrderEvent::Kind ParseOrderKind(const std::string& s, const LineReader& r) {
  for (OrderEvent::Kind k : {OrderEvent::Kind::kAssigned, OrderEvent::Kind::kPickedUp,
                             OrderEvent::Kind::kDelivered, OrderEvent::Kind::kDropped}) {
    if (s == ToString(k)) return k;
  }
  r.Fail("unknown order event '" + s + "'");
}

// [[kind, order, drone, node], ...] of a lifelong step (or of an episode's reset).
std::vector<OrderEvent> ParseOrderEvents(const json& a, const LineReader& r, size_t max_orders,
                                         int drones, int nn) {
  std::vector<OrderEvent> out;
  for (const json& e : r.Array(a, "orders", size_t{4} * drones + 16)) {
    r.Array(e, "order event", 4);
    if (e.size() != 4) r.Fail("an order event is [kind, order, drone, node]");
    OrderEvent ev;
    ev.kind = ParseOrderKind(r.Str(e[0], "kind"), r);
    ev.order = static_cast<int>(r.Int(e[1], "order", 0, static_cast<int64_t>(max_orders) - 1));
    ev.drone = static_cast<DroneId>(r.Int(e[2], "drone", 0, drones - 1));
    ev.node = static_cast<NodeId>(r.Int(e[3], "node", 0, nn - 1));
    out.push_back(ev);
  }
  return out;
}

EventType ParseEventType(const std::string& s, const LineReader& r) {
  for (EventType t : {EventType::kArrived, EventType::kVertexCollision, EventType::kEdgeCollision,
                      EventType::kInvalidAction}) {
    if (s == ToString(t)) return t;
  }
  r.Fail("unknown event type '" + s + "'");
}

}  // namespace

Replay ParseReplay(const std::string& text, const std::string& what, const ReplayLimits& limits) {
  LineReader r(what, limits);
  Replay replay;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  ReplayEpisode* open = nullptr;
  constexpr int64_t kIntMax = std::numeric_limits<int32_t>::max();
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const json j = r.Parse(line, n);
    if (n == 1) {
      if (r.Str(r.Field(j, "format"), "format") != kReplayFormat) {
        r.Fail(std::string("not a ") + kReplayFormat + " file");
      }
      ReplayHeader& h = replay.header;
      h.map = r.Str(r.Field(j, "map"), "map");
      h.map_hash = r.Str(r.Field(j, "map_hash"), "map_hash");
      h.rules = r.Str(r.Field(j, "rules"), "rules");
      try {
        h.world.rules = ParseRuleSet(h.rules);
      } catch (const std::exception& e) {
        r.Fail("unsupported rules '" + h.rules + "'");
      }
      if (h.world.rules == RuleSetKind::kDrp) {
        DrpConfig& d = h.drp;
        try {
          d.collision = ParseDrpCollision(r.Str(r.Field(j, "drp_collision"), "drp_collision"));
        } catch (const std::exception& e) {
          r.Fail(e.what());
        }
        d.speed = r.Real(r.Field(j, "drp_speed"), "drp_speed");
        if (!(d.speed > 0)) r.Fail("'drp_speed' must be > 0");
        const json& rw = r.Field(j, "drp_rewards");
        d.rewards.goal = r.Real(r.Field(rw, "goal"), "drp_rewards.goal");
        d.rewards.collision = r.Real(r.Field(rw, "collision"), "drp_rewards.collision");
        d.rewards.wait = r.Real(r.Field(rw, "wait"), "drp_rewards.wait");
        d.rewards.move = r.Real(r.Field(rw, "move"), "drp_rewards.move");
      }
      if (j.contains("mode")) {
        const std::string mode = r.Str(j["mode"], "mode");
        if (mode != "lifelong") r.Fail("unsupported mode '" + mode + "' (expected lifelong)");
        h.lifelong = true;
        h.assigner = r.Str(r.Field(j, "assigner"), "assigner");
        h.collisions = r.Bool(r.Field(j, "collisions"), "collisions");
      }
      h.world.vanish_at_goal = r.Bool(r.Field(j, "vanish_at_goal"), "vanish_at_goal");
      try {
        h.world.on_collision =
            ParseCollisionMode(r.Str(r.Field(j, "on_collision"), "on_collision"));
      } catch (const std::exception& e) {
        r.Fail(e.what());
      }
      h.world.max_steps =
          static_cast<int>(r.Int(r.Field(j, "max_steps"), "max_steps", 1, limits.max_steps));
      const json& seed = r.Field(j, "seed");
      if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<int64_t>() >= 0)) {
        r.Fail("'seed' must be a non-negative integer");
      }
      h.seed = seed.get<uint64_t>();
      h.policy = r.Str(r.Field(j, "policy"), "policy");
      h.version = r.Str(r.Field(j, "version"), "version");
      const double step_length = r.Real(r.Field(j, "step_length"), "step_length");
      if (!(step_length > 0)) r.Fail("'step_length' must be > 0");
      auto g = std::make_shared<Graph>(step_length);
      const json& nodes = r.Array(r.Field(j, "nodes"), "nodes", limits.max_nodes);
      for (const json& p : nodes) {
        r.Array(p, "nodes[i]", 2);
        if (p.size() != 2) r.Fail("a node is [x, y]");
        g->AddNode(Node{"", r.Real(p[0], "x"), r.Real(p[1], "y")});
      }
      const json& edges =
          r.Array(r.Field(j, "edges"), "edges", static_cast<size_t>(limits.max_nodes) * 16);
      for (const json& e : edges) {
        r.Array(e, "edges[i]", 4);
        if (e.size() != 4) r.Fail("an edge is [u, v, cost, steps]");
        const auto u = static_cast<NodeId>(r.Int(e[0], "u", 0, g->NumNodes() - 1));
        const auto v = static_cast<NodeId>(r.Int(e[1], "v", 0, g->NumNodes() - 1));
        EdgeId id = kNoEdge;
        try {
          id = g->AddEdge(u, v, r.Real(e[2], "cost"));
        } catch (const std::exception& ex) {
          r.Fail(ex.what());
        }
        if (g->edge(id).steps != r.Int(e[3], "steps", 1, kIntMax)) {
          r.Fail("edge " + std::to_string(u) + "-" + std::to_string(v) +
                 ": steps do not follow from cost and step_length");
        }
      }
      if (MapHash(*g) != h.map_hash) r.Fail("map_hash does not match the graph in the file");
      h.graph = g;
      continue;
    }
    if (!replay.header.graph) r.Fail("no header");
    const int nn = replay.header.graph->NumNodes();
    if (j.contains("episode")) {
      if (open) r.Fail("episode started before the previous one ended");
      replay.episodes.emplace_back();
      open = &replay.episodes.back();
      open->episode = r.Int(j["episode"], "episode", 0, std::numeric_limits<int64_t>::max());
      for (const char* key : {"starts", "goals"}) {
        const json& a = r.Array(r.Field(j, key), key, limits.max_drones);
        std::vector<NodeId>& out = key[0] == 's' ? open->task.starts : open->task.goals;
        for (const json& x : a) out.push_back(static_cast<NodeId>(r.Int(x, key, 0, nn - 1)));
      }
      if (replay.header.lifelong) {  // drones start idle: the goals repeat the starts
        std::vector<char> used(nn, 0);
        for (NodeId v : open->task.starts) {
          if (used[v]++) r.Fail("invalid task: start " + std::to_string(v) + " is shared");
        }
        if (open->task.goals.size() != open->task.starts.size()) {
          r.Fail("invalid task: one goal per start expected");
        }
        constexpr size_t kMaxOrders = 10'000'000;
        for (const json& o : r.Array(r.Field(j, "orders"), "orders", kMaxOrders)) {
          r.Array(o, "order", 4);
          if (o.size() != 4) r.Fail("an order is [step, pickup, dropoff, deadline]");
          Order order;
          order.id = static_cast<int>(open->orders.size());
          order.arrival = static_cast<int>(r.Int(o[0], "step", 0, kIntMax));
          order.pickup = static_cast<NodeId>(r.Int(o[1], "pickup", 0, nn - 1));
          order.dropoff = static_cast<NodeId>(r.Int(o[2], "dropoff", 0, nn - 1));
          order.deadline = static_cast<int>(r.Int(o[3], "deadline", -1, kIntMax));
          if (!open->orders.empty() && order.arrival < open->orders.back().arrival) {
            r.Fail("orders out of arrival order");
          }
          open->orders.push_back(order);
        }
        open->start_orders = ParseOrderEvents(r.Field(j, "start_orders"), r, open->orders.size(),
                                              open->task.NumDrones(), nn);
      } else {
        const std::string bad = ValidateTask(open->task, nn);
        if (!bad.empty()) r.Fail("invalid task: " + bad);
      }
    } else if (j.contains("t")) {
      if (!open) r.Fail("step outside an episode");
      const int drones = open->task.NumDrones();
      ReplayStep s;
      s.t = static_cast<int>(r.Int(j["t"], "t", 1, limits.max_steps));
      if (s.t != static_cast<int>(open->steps.size()) + 1) r.Fail("steps out of order");
      const json& a = r.Array(r.Field(j, "actions"), "actions", drones);
      if (static_cast<int>(a.size()) != drones) r.Fail("one action per drone expected");
      for (const json& x : a)
        s.actions.push_back(static_cast<NodeId>(r.Int(x, "action", -1, kIntMax)));
      const json& ds = r.Array(r.Field(j, "drones"), "drones", drones);
      if (static_cast<int>(ds.size()) != drones) r.Fail("one state per drone expected");
      for (const json& d : ds) {
        r.Array(d, "drone", 5);
        if (d.size() != 5) r.Fail("a drone is [node, next, progress, edge_steps, status]");
        DroneState st;
        st.pos.node = static_cast<NodeId>(r.Int(d[0], "node", 0, nn - 1));
        st.pos.next = static_cast<NodeId>(r.Int(d[1], "next", -1, nn - 1));
        st.pos.progress = static_cast<int>(r.Int(d[2], "progress", 0, kIntMax));
        st.pos.edge_steps = static_cast<int>(r.Int(d[3], "edge_steps", 0, kIntMax));
        st.status = static_cast<DroneStatus>(r.Int(d[4], "status", 0, 2));
        s.drones.push_back(st);
      }
      for (const json& e :
           r.Array(r.Field(j, "events"), "events", size_t{4} * drones * drones + 16)) {
        r.Array(e, "event", 5);
        if (e.size() != 5) r.Fail("an event is [type, drone, other, node, node2]");
        Event ev;
        ev.type = ParseEventType(r.Str(e[0], "type"), r);
        ev.drone = static_cast<DroneId>(r.Int(e[1], "drone", -1, drones - 1));
        ev.other = static_cast<DroneId>(r.Int(e[2], "other", -1, drones - 1));
        // An invalid action's node is the raw action the drone sent (any int32: it waited);
        // every other event names nodes of the graph, which the renderer and the check index.
        if (ev.type == EventType::kInvalidAction) {
          ev.node = static_cast<NodeId>(
              r.Int(e[3], "node", std::numeric_limits<int32_t>::min(), kIntMax));
        } else {
          ev.node = static_cast<NodeId>(r.Int(e[3], "node", 0, nn - 1));
        }
        ev.node2 = static_cast<NodeId>(
            r.Int(e[4], "node2", ev.type == EventType::kEdgeCollision ? 0 : -1, nn - 1));
        s.events.push_back(ev);
      }
      s.team_reward = r.Real(r.Field(j, "team_reward"), "team_reward");
      if (replay.header.world.rules == RuleSetKind::kDrp) {
        const json& ps = r.Array(r.Field(j, "drp"), "drp", drones);
        if (static_cast<int>(ps.size()) != drones) r.Fail("one DRP state per drone expected");
        for (const json& p : ps) {
          r.Array(p, "drp[i]", 7);
          if (p.size() != 7) r.Fail("a DRP state is [x, y, at, start, target, reached, done]");
          ReplayDrpDrone d;
          d.x = r.Real(p[0], "x");
          d.y = r.Real(p[1], "y");
          d.at = static_cast<NodeId>(r.Int(p[2], "at", -1, nn - 1));
          d.start = static_cast<NodeId>(r.Int(p[3], "start", -1, nn - 1));
          d.target = static_cast<NodeId>(r.Int(p[4], "target", -1, nn - 1));
          d.reached = r.Bool(p[5], "reached");
          d.done = r.Bool(p[6], "done");
          s.drp.push_back(d);
        }
      }
      if (replay.header.lifelong) {
        s.orders = ParseOrderEvents(r.Field(j, "orders"), r, open->orders.size(), drones, nn);
      }
      open->steps.push_back(std::move(s));
    } else if (j.contains("end")) {
      if (!open) r.Fail("end outside an episode");
      open->terminated = r.Bool(r.Field(j, "terminated"), "terminated");
      open->truncated = r.Bool(r.Field(j, "truncated"), "truncated");
      open->team_cost = static_cast<int>(r.Int(r.Field(j, "team_cost"), "team_cost", 0, kIntMax));
      if (j.contains("aborted")) open->aborted = r.Bool(j["aborted"], "aborted");
      open = nullptr;
    } else {
      r.Fail("a line is a header, an episode start, a step or an end");
    }
  }
  if (!replay.header.graph) throw std::runtime_error(what + ": empty replay file");
  if (open) throw std::runtime_error(what + ": the last episode has no end line");
  return replay;
}

Replay ReadReplay(const std::string& path, const ReplayLimits& limits) {
  const uint64_t max_bytes = limits.max_bytes < 0 ? 0 : static_cast<uint64_t>(limits.max_bytes);
  return ParseReplay(ReadRegularFile(path, max_bytes, "replay file"), path, limits);
}

}  // namespace skylane
