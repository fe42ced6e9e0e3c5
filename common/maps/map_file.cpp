#include "common/maps/map_file.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "common/core/file_read.h"
#include "common/maps/json_input.h"

namespace skylane {
namespace {

using nlohmann::json;

// A node id is a non-empty string or an integer (0.9, 6.9e67 or an object are refused).
std::string IdText(const json& id) {
  if (id.is_string()) return id.get<std::string>();
  if (const auto v =
          IntegerIn(id, std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max()))
    return std::to_string(*v);
  return "";
}

double Number(const json& obj, const char* key, const std::string& where, bool required,
              double fallback) {
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) throw MapError(where + ": missing \"" + key + "\"");
    return fallback;
  }
  if (!it->is_number())
    throw MapError(where + ": \"" + key + "\" must be a number, got " + Excerpt(*it));
  return it->get<double>();
}

}  // namespace

Map ParseMap(const std::string& text, const std::string& source, const MapLoadOptions& options) {
  json doc;
  try {
    doc = ParseJsonInput(text, source);
  } catch (const std::runtime_error& e) {
    throw MapError(e.what());
  }
  if (!doc.is_object()) throw MapError(source + ": top level must be an object");
  Map map;
  map.source = source;
  map.name = std::filesystem::path(source).stem().string();
  if (doc.contains("name")) {
    if (!doc["name"].is_string())
      throw MapError(source + ": \"name\" must be a string, got " + Excerpt(doc["name"]));
    map.name = doc["name"].get<std::string>();
  }
  const double step_length = Number(doc, "step_length", source, false, kDefaultStepLength);
  if (!(step_length > 0) || !std::isfinite(step_length)) {
    throw MapError(source + ": step_length must be a finite number > 0, got " +
                   Excerpt(doc["step_length"]));
  }
  auto graph = std::make_shared<Graph>(step_length);
  if (!doc.contains("nodes") || !doc["nodes"].is_array()) {
    throw MapError(source + ": missing \"nodes\" array");
  }
  if (doc["nodes"].empty()) throw MapError(source + ": empty map (no nodes)");
  if (doc["nodes"].size() > static_cast<size_t>(kMaxNodes)) {
    throw MapError(source + ": nodes: " + std::to_string(doc["nodes"].size()) +
                   " nodes, more than the limit of " + std::to_string(kMaxNodes));
  }
  std::unordered_map<std::string, NodeId> ids;
  for (size_t i = 0; i < doc["nodes"].size(); ++i) {
    const json& n = doc["nodes"][i];
    const std::string where = source + ": nodes[" + std::to_string(i) + "]";
    if (!n.is_object()) throw MapError(where + ": must be an object");
    if (!n.contains("id")) throw MapError(where + ": missing \"id\"");
    const std::string id = IdText(n["id"]);
    if (id.empty())
      throw MapError(where + ": \"id\" must be a non-empty string or an integer, got " +
                     Excerpt(n["id"]));
    if (ids.count(id)) throw MapError(where + ": duplicate node id " + Excerpt(n["id"]));
    Node node;
    node.name = n.contains("name") && n["name"].is_string() ? n["name"].get<std::string>() : id;
    node.x = Number(n, "x", where, false, 0.0);
    node.y = Number(n, "y", where, false, 0.0);
    if (!std::isfinite(node.x) || !std::isfinite(node.y))
      throw MapError(where + ": non-finite coordinate");
    ids[id] = graph->AddNode(node);
    map.file_ids.push_back(id);
  }
  if (!doc.contains("edges") || !doc["edges"].is_array()) {
    throw MapError(source + ": missing \"edges\" array");
  }
  for (size_t i = 0; i < doc["edges"].size(); ++i) {
    const json& e = doc["edges"][i];
    const std::string where = source + ": edges[" + std::to_string(i) + "]";
    if (!e.is_object()) throw MapError(where + ": must be an object");
    NodeId end[2];
    const char* keys[2] = {"u", "v"};
    for (int k = 0; k < 2; ++k) {
      if (!e.contains(keys[k])) throw MapError(where + ": missing \"" + keys[k] + "\"");
      auto it = ids.find(IdText(e[keys[k]]));
      if (it == ids.end()) {
        throw MapError(where + ": unknown node " + Excerpt(e[keys[k]]) + " (\"" + keys[k] + "\")");
      }
      end[k] = it->second;
    }
    if (end[0] == end[1]) throw MapError(where + ": self loop on node " + Excerpt(e["u"]));
    if (graph->Adjacent(end[0], end[1])) {
      throw MapError(where + ": duplicate edge " + Excerpt(e["u"]) + "-" + Excerpt(e["v"]));
    }
    double cost;
    if (e.contains("cost")) {
      cost = Number(e, "cost", where, true, 0.0);
    } else {
      const Node& a = graph->node(end[0]);
      const Node& b = graph->node(end[1]);
      cost = std::hypot(a.x - b.x, a.y - b.y);
    }
    if (!std::isfinite(cost) || cost <= 0) {
      throw MapError(where + ": cost must be finite and > 0, got " +
                     (e.contains("cost") ? Excerpt(e["cost"]) : std::to_string(cost)));
    }
    try {
      graph->AddEdge(end[0], end[1], cost);  // checks the steps against kMaxEdgeSteps
    } catch (const std::invalid_argument& x) {
      throw MapError(where + ": \"cost\": " + x.what());
    }
  }
  if (!options.allow_disconnected && !graph->IsConnected()) {
    throw MapError(source + ": the graph is disconnected (pass allow_disconnected to accept it)");
  }
  // Nesting is bounded by kMaxJsonDepth, so re-serialising the metadata cannot recurse deeply.
  if (doc.contains("metadata")) map.metadata_json = doc["metadata"].dump();
  map.graph = std::move(graph);
  return map;
}

Map LoadMap(const std::string& path, const MapLoadOptions& options) {
  std::string text;
  try {
    text = ReadRegularFile(path, kMaxMapFileBytes, "map file");
  } catch (const FileReadError& e) {
    throw MapError(e.what());
  }
  return ParseMap(text, path, options);
}

std::string SerializeMap(const Map& map) {
  json doc;
  doc["format"] = "skylane-map";
  doc["version"] = 1;
  doc["name"] = map.name;
  doc["step_length"] = map.graph->step_length();
  json nodes = json::array();
  for (NodeId i = 0; i < map.graph->NumNodes(); ++i) {
    const Node& n = map.graph->node(i);
    json jn = {{"id", i}, {"x", n.x}, {"y", n.y}};
    if (!n.name.empty() && n.name != std::to_string(i)) jn["name"] = n.name;
    nodes.push_back(jn);
  }
  json edges = json::array();
  for (const Edge& e : map.graph->edges())
    edges.push_back({{"u", e.u}, {"v", e.v}, {"cost", e.cost}});
  doc["nodes"] = nodes;
  doc["edges"] = edges;
  doc["metadata"] = json::parse(map.metadata_json.empty() ? "{}" : map.metadata_json);
  return doc.dump(1) + "\n";
}

void SaveMap(const Map& map, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw MapError(path + ": cannot write map file");
    out << SerializeMap(map);
  }
  std::filesystem::rename(tmp, path);
}

std::string ShippedMapsDir() {
  const char* env = std::getenv("SKYLANE_MAPS_DIR");
  return (env && *env) ? std::string(env) : std::string(SKYLANE_MAPS_DIR);
}

std::string ResolveMapPath(const std::string& name_or_path) {
  if (std::filesystem::exists(name_or_path)) return name_or_path;
  const std::string shipped = ShippedMapsDir() + "/" + name_or_path + ".json";
  if (std::filesystem::exists(shipped)) return shipped;
  throw MapError(name_or_path + ": no such map file, and no shipped map of that name in " +
                 ShippedMapsDir());
}

}  // namespace skylane
