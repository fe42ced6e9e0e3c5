#include "replay.h"

#include <charconv>
#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/drp/drp_episode.h"
#include "common/drp/drp_map.h"
#include "recording.h"

namespace skylane::drp {
namespace {

using nlohmann::json;

// Thrown on the first difference: field and both values, already formatted.
struct Difference {
  std::string field;
  std::string recorded;
  std::string replayed;
};

std::string Show(double v) {  // the shortest text that reads back as v (like Python's repr)
  char text[64];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;
  return std::string(text, end);
}

class Comparer {
 public:
  explicit Comparer(double tolerance) : tolerance_(tolerance) {}

  void Number(const std::string& field, const json& recorded, double mine) const {
    if (!recorded.is_number()) throw Difference{field, recorded.dump(), Show(mine)};
    const double r = recorded.get<double>();
    if (!(std::fabs(r - mine) <= tolerance_)) throw Difference{field, Show(r), Show(mine)};
  }
  void Integer(const std::string& field, const json& recorded, long mine) const {
    if (!recorded.is_number_integer() || recorded.get<long>() != mine) {
      throw Difference{field, recorded.dump(), std::to_string(mine)};
    }
  }
  void Bool(const std::string& field, const json& recorded, bool mine) const {
    if (!recorded.is_boolean() || recorded.get<bool>() != mine) {
      throw Difference{field, recorded.dump(), mine ? "true" : "false"};
    }
  }
  void Text(const std::string& field, const json& recorded, const std::string& mine) const {
    if (!recorded.is_string() || recorded.get<std::string>() != mine) {
      throw Difference{field, recorded.dump(), "\"" + mine + "\""};
    }
  }
  void Size(const std::string& field, const json& recorded, size_t mine) const {
    if (!recorded.is_array() || recorded.size() != mine) {
      throw Difference{field + " (length)",
                       recorded.is_array() ? std::to_string(recorded.size()) : recorded.dump(),
                       std::to_string(mine)};
    }
  }

 private:
  double tolerance_;
};

const json& Field(const json& object, const char* key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    throw std::runtime_error(where + ": missing \"" + key + "\"");
  }
  return object.at(key);
}

std::string Index(const std::string& field, size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

void CompareObservations(const Comparer& c, const std::string& field, const json& recorded,
                         const DrpEpisode& episode) {
  c.Size(field, recorded, episode.NumDrones());
  std::vector<double> obs;
  for (int i = 0; i < episode.NumDrones(); ++i) {
    episode.Observation(i, &obs);
    const std::string fi = Index(field, i);
    c.Size(fi, recorded[i], obs.size());
    for (size_t k = 0; k < obs.size(); ++k) c.Number(Index(fi, k), recorded[i][k], obs[k]);
  }
}

void ComparePlaces(const Comparer& c, const std::string& field, const json& recorded,
                   const DrpEpisode& episode) {
  c.Size(field, recorded, episode.NumDrones());
  for (int i = 0; i < episode.NumDrones(); ++i) {
    const DrpPlace p = episode.Place(i);
    const std::string fi = Index(field, i);
    const json& r = recorded[i];
    c.Text(fi + ".type", Field(r, "type", fi), p.on_edge ? "e" : "n");
    if (!p.on_edge) {
      c.Integer(fi + ".pos", Field(r, "pos", fi), p.node);
      continue;
    }
    const json& pos = Field(r, "pos", fi);
    c.Size(fi + ".pos", pos, 2);
    c.Integer(fi + ".pos[0]", pos[0], p.edge_a);
    c.Integer(fi + ".pos[1]", pos[1], p.edge_b);
    c.Integer(fi + ".current_start", Field(r, "current_start", fi), p.current_start);
    c.Integer(fi + ".current_goal", Field(r, "current_goal", fi), p.current_goal);
  }
}

// A step's joint actions: node ids, or null (a Python None, which the reference's
// availability test rejects: the drone waits), read as kNoNode.
std::vector<NodeId> RecordedActions(const json& j, const std::string& where) {
  if (!j.is_array()) throw std::runtime_error(where + ": expected an array of actions");
  std::vector<NodeId> out;
  for (const auto& v : j) {
    if (v.is_null()) {
      out.push_back(kNoNode);
    } else if (v.is_number_integer()) {
      out.push_back(v.get<NodeId>());
    } else {
      throw std::runtime_error(where + ": not a node id or null: " + v.dump());
    }
  }
  return out;
}

DrpConfig ConfigOf(const json& e, const std::string& where) {
  DrpConfig config;
  config.speed = Field(e, "speed", where).get<double>();
  config.time_limit = Field(e, "time_limit", where).get<int>();
  config.collision = ParseDrpCollision(Field(e, "collision", where).get<std::string>());
  const json& r = Field(e, "reward_list", where);
  config.rewards.goal = Field(r, "goal", where).get<double>();
  config.rewards.collision = Field(r, "collision", where).get<double>();
  config.rewards.wait = Field(r, "wait", where).get<double>();
  config.rewards.move = Field(r, "move", where).get<double>();
  if (e.contains("state_repre") && e["state_repre"] != "onehot_fov") {
    throw std::runtime_error(where + ": state_repre " + e["state_repre"].dump() +
                             " is not supported (only onehot_fov)");
  }
  return config;
}

// Replays one episode; throws Difference (with the step in `*step`) on the first mismatch.
int ReplayEpisode(const json& e, const std::string& where, const Map& map, const Comparer& c,
                  int* step) {
  *step = 0;
  const Graph& g = *map.graph;
  const json& node_xy = Field(e, "node_xy", where);
  if (!node_xy.is_object() || static_cast<int>(node_xy.size()) != g.NumNodes()) {
    throw Difference{"node_xy (nodes)", std::to_string(node_xy.size()),
                     std::to_string(g.NumNodes())};
  }
  for (NodeId v = 0; v < g.NumNodes(); ++v) {
    const std::string key = std::to_string(v);
    const json& xy = Field(node_xy, key.c_str(), where + ": node_xy");
    c.Number("node_xy[" + key + "][0]", xy.at(0), g.node(v).x);
    c.Number("node_xy[" + key + "][1]", xy.at(1), g.node(v).y);
  }
  DrpEpisode episode(map.graph, ConfigOf(e, where));
  const auto starts = NodeIds(Field(e, "starts", where), where + ": starts");
  const auto goals = NodeIds(Field(e, "goals", where), where + ": goals");
  c.Integer("drones", Field(e, "drones", where), static_cast<long>(starts.size()));
  episode.Reset(starts, goals);
  const json& reset = Field(e, "reset", where);
  CompareObservations(c, "reset.obs", Field(reset, "obs", where), episode);
  ComparePlaces(c, "reset.pos_list", Field(reset, "pos_list", where), episode);
  const json& steps = Field(e, "steps", where);
  const int n = episode.NumDrones();
  for (const json& s : steps) {
    ++*step;
    if (episode.done()) throw Difference{"done", "episode goes on", "episode ended"};
    const auto actions = RecordedActions(Field(s, "actions", where), where + ": actions");
    c.Size("actions", Field(s, "actions", where), n);
    episode.Step(actions.data());
    CompareObservations(c, "obs", Field(s, "obs", where), episode);
    const json& rewards = Field(s, "rewards", where);
    c.Size("rewards", rewards, n);
    for (int i = 0; i < n; ++i) c.Number(Index("rewards", i), rewards[i], episode.rewards()[i]);
    const json& dones = Field(s, "dones", where);
    c.Size("dones", dones, n);
    for (int i = 0; i < n; ++i) c.Bool(Index("dones", i), dones[i], episode.drones()[i].done);
    const json& info = Field(s, "info", where);
    c.Bool("info.goal", Field(info, "goal", where), episode.goal());
    c.Bool("info.collision", Field(info, "collision", where), episode.collided());
    c.Bool("info.timeup", Field(info, "timeup", where), episode.timeup());
    c.Integer("info.step", Field(info, "step", where), episode.step());
    const json& wait = Field(info, "wait", where);
    const json& dist = Field(info, "distance_from_start", where);
    c.Size("info.wait", wait, n);
    c.Size("info.distance_from_start", dist, n);
    for (int i = 0; i < n; ++i) {
      c.Number(Index("info.wait", i), wait[i], episode.drones()[i].wait);
      c.Number(Index("info.distance_from_start", i), dist[i], episode.drones()[i].distance);
    }
    const json& xy = Field(s, "xy", where);
    c.Size("xy", xy, n);
    for (int i = 0; i < n; ++i) {
      c.Size(Index("xy", i), xy[i], 2);
      c.Number(Index("xy", i) + "[0]", xy[i][0], episode.drones()[i].x);
      c.Number(Index("xy", i) + "[1]", xy[i][1], episode.drones()[i].y);
    }
    ComparePlaces(c, "pos_list", Field(s, "pos_list", where), episode);
  }
  if (e.contains("result")) {
    const json& r = e["result"];
    c.Bool("done after the last step", json(true), episode.done());
    c.Text("result.result", Field(r, "result", where), ToString(episode.outcome()));
    c.Integer("result.termination_time", Field(r, "termination_time", where), episode.step());
  }
  return static_cast<int>(steps.size());
}

}  // namespace

ReplayReport Replay(const std::vector<std::string>& lines, const std::string& maps_dir,
                    double tolerance) {
  ReplayReport report;
  const Comparer c(tolerance);
  std::map<std::string, Map> maps;
  for (size_t k = 0; k < lines.size(); ++k) {
    const std::string where = "episode " + std::to_string(k + 1);
    json e;
    try {
      e = json::parse(lines[k]);
    } catch (const json::exception& ex) {
      throw std::runtime_error(where + ": not JSON: " + ex.what());
    }
    const std::string name = Field(e, "map", where).get<std::string>();
    auto it = maps.find(name);
    if (it == maps.end()) it = maps.emplace(name, LoadDrpMapNamed(maps_dir, name)).first;
    ++report.episodes;
    int step = 0;
    try {
      report.steps += ReplayEpisode(e, where, it->second, c, &step);
      ++report.identical;
    } catch (const Difference& d) {
      report.first_difference = where + " (map " + name + ", " +
                                Field(e, "collision", where).dump() + ") step " +
                                std::to_string(step) + " field " + d.field + ": recorded " +
                                d.recorded + ", skylane " + d.replayed;
      report.episodes = static_cast<int>(lines.size());
      return report;
    } catch (const json::exception& ex) {
      throw std::runtime_error(where + ": malformed: " + ex.what());
    }
  }
  return report;
}

}  // namespace skylane::drp
