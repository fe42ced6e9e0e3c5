#include "actions_check.h"

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/drp/drp_episode.h"
#include "common/core/file_read.h"
#include "common/drp/drp_map.h"
#include "recording.h"

namespace skylane::drp {

ActionsCheck CheckActions(const std::string& actions_path, const std::vector<Problem>& problems,
                          const std::string& maps_dir) {
  const std::string text = ReadRegularFile(actions_path, kMaxDrpFileBytes, "actions file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(actions_path + ": not JSON: " + e.what());
  }
  if (!j.contains("problems") || !j["problems"].is_array()) {
    throw std::runtime_error(actions_path + ": expected a \"problems\" array");
  }
  std::map<int, const Problem*> by_id;
  for (const Problem& p : problems) by_id[p.id] = &p;
  std::map<std::string, std::shared_ptr<const Graph>> graphs;
  const DrpConfig config;  // the challenge: speed 5, terminated, 100 steps
  ActionsCheck check;
  for (size_t k = 0; k < j["problems"].size(); ++k) {
    const nlohmann::json& entry = j["problems"][k];
    const std::string where = actions_path + ": problems[" + std::to_string(k) + "]";
    if (!entry.contains("id") || !entry["id"].is_number_integer() || !entry.contains("actions") ||
        !entry["actions"].is_array()) {
      throw std::runtime_error(where + ": expected an integer \"id\" and an \"actions\" array");
    }
    const int id = entry["id"].get<int>();
    const auto found = by_id.find(id);
    if (found == by_id.end()) {
      throw std::runtime_error(where + ": id " + std::to_string(id) + " is not a problem");
    }
    const Problem& p = *found->second;
    auto& graph = graphs[p.map];
    if (!graph) graph = LoadDrpMapNamed(maps_dir, p.map, config.speed).graph;
    DrpEpisode e(graph, config);
    e.Reset(p.starts, p.goals);
    const auto& rows = entry["actions"];
    for (size_t t = 0; t < rows.size() && !e.done(); ++t) {
      const std::string row_where = where + ".actions[" + std::to_string(t) + "]";
      const std::vector<NodeId> a = NodeIds(rows[t], row_where);
      if (a.size() != p.starts.size()) {
        throw std::runtime_error(row_where + ": " + std::to_string(a.size()) + " actions for " +
                                 std::to_string(p.starts.size()) + " drones");
      }
      for (NodeId v : a) {
        if (!graph->ValidNode(v)) {
          throw std::runtime_error(row_where + ": action " + std::to_string(v) + " is not a node");
        }
      }
      e.Step(a.data());
    }
    while (!e.done()) e.Step(p.goals.data());
    ++check.problems;
    if (e.collisions() > 0) {
      ++check.collisions;
      if (check.first_collision.empty()) {
        check.first_collision =
            "problem " + std::to_string(id) + " step " + std::to_string(e.step());
      }
    }
    check.all_arrived += e.AllReached() ? 1 : 0;
    for (const DrpDrone& d : e.drones()) {
      check.final_cost += d.arrival_step > 0 ? d.arrival_step : config.time_limit;
    }
  }
  return check;
}

}  // namespace skylane::drp
