#include "common/maps/scenario.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/core/file_read.h"
#include "common/core/graph.h"
#include "common/maps/json_input.h"

namespace skylane {

namespace {

// A JSON array of node ids: integers in [0, kMaxNodes) only (0.9 or 6.9e67 are refused before
// any conversion).
std::vector<NodeId> NodeIds(const nlohmann::json& v, const std::string& where) {
  if (!v.is_array()) throw std::runtime_error(where + ": must be an array of node ids");
  if (v.size() > static_cast<size_t>(kMaxNodes)) {
    throw std::runtime_error(where + ": " + std::to_string(v.size()) +
                             " entries, more than the limit of " + std::to_string(kMaxNodes));
  }
  std::vector<NodeId> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const auto id = IntegerIn(v[i], 0, kMaxNodes - 1);
    if (!id) {
      throw std::runtime_error(where + "[" + std::to_string(i) +
                               "]: a node id must be an integer in [0, " +
                               std::to_string(kMaxNodes - 1) + "], got " + Excerpt(v[i]));
    }
    out.push_back(static_cast<NodeId>(*id));
  }
  return out;
}

}  // namespace

Scenario ParseScenario(const std::string& text, const std::string& source, int num_nodes) {
  using nlohmann::json;
  const json doc = ParseJsonInput(text, source);
  if (!doc.is_object() || !doc.contains("episodes") || !doc["episodes"].is_array()) {
    throw std::runtime_error(source + ": expected an object with an \"episodes\" array");
  }
  Scenario sc;
  if (doc.contains("map")) {
    if (!doc["map"].is_string()) {
      throw std::runtime_error(source + ": \"map\" must be a string (the map's name), got " +
                               Excerpt(doc["map"]));
    }
    sc.map = doc["map"].get<std::string>();
  }
  for (size_t i = 0; i < doc["episodes"].size(); ++i) {
    const json& e = doc["episodes"][i];
    const std::string where = source + ": episodes[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("starts") || !e.contains("goals")) {
      throw std::runtime_error(where + ": needs \"starts\" and \"goals\"");
    }
    Task t;
    t.starts = NodeIds(e["starts"], where + ".starts");
    t.goals = NodeIds(e["goals"], where + ".goals");
    if (num_nodes > 0) {
      const std::string problem = ValidateTask(t, num_nodes);
      if (!problem.empty()) throw std::runtime_error(where + ": " + problem);
    }
    sc.episodes.push_back(std::move(t));
  }
  return sc;
}

Scenario LoadScenario(const std::string& path, int num_nodes) {
  return ParseScenario(ReadRegularFile(path, kMaxScenarioFileBytes, "scenario file"), path,
                       num_nodes);
}

std::string SerializeScenario(const Scenario& scenario) {
  nlohmann::json doc;
  doc["map"] = scenario.map;
  doc["episodes"] = nlohmann::json::array();
  for (const Task& t : scenario.episodes) {
    doc["episodes"].push_back({{"starts", t.starts}, {"goals", t.goals}});
  }
  return doc.dump() + "\n";
}

}  // namespace skylane
