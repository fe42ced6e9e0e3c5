#include "common/maps/scenario.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace skylane {

Scenario ParseScenario(const std::string& text, const std::string& source, int num_nodes) {
  using nlohmann::json;
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw std::runtime_error(source + ": invalid JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("episodes") || !doc["episodes"].is_array()) {
    throw std::runtime_error(source + ": expected an object with an \"episodes\" array");
  }
  Scenario sc;
  sc.map = doc.value("map", "");
  for (size_t i = 0; i < doc["episodes"].size(); ++i) {
    const json& e = doc["episodes"][i];
    const std::string where = source + ": episodes[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("starts") || !e.contains("goals")) {
      throw std::runtime_error(where + ": needs \"starts\" and \"goals\"");
    }
    Task t;
    try {
      t.starts = e["starts"].get<std::vector<NodeId>>();
      t.goals = e["goals"].get<std::vector<NodeId>>();
    } catch (const json::exception&) {
      throw std::runtime_error(where + ": starts and goals must be arrays of node ids");
    }
    if (num_nodes > 0) {
      const std::string problem = ValidateTask(t, num_nodes);
      if (!problem.empty()) throw std::runtime_error(where + ": " + problem);
    }
    sc.episodes.push_back(std::move(t));
  }
  return sc;
}

Scenario LoadScenario(const std::string& path, int num_nodes) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open scenario file");
  std::stringstream buf;
  buf << in.rdbuf();
  return ParseScenario(buf.str(), path, num_nodes);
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
