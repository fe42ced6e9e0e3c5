#include "common/drp/drp_map.h"

#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "common/core/file_read.h"
#include "common/drp/python_round.h"
#include "common/maps/map_file.h"

namespace skylane {
namespace {

constexpr std::array<const char*, 8> kPlanarMaps = {"map_3x3",    "map_5x4",   "map_8x5",
                                                    "map_10x6",   "map_10x8",  "map_10x10",
                                                    "map_aoba00", "map_aoba01"};
constexpr double kLonLatScale = 1e5;

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Rows after the header; blank lines are skipped. Each row is (line number, cells).
std::vector<std::pair<int, std::vector<std::string>>> ReadCsv(const std::string& path) {
  std::istringstream in;
  try {
    in.str(ReadRegularFile(path, kMaxMapFileBytes, "DRP map file"));
  } catch (const FileReadError& e) {
    throw MapError(e.what());
  }
  std::vector<std::pair<int, std::vector<std::string>>> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    if (++number == 1 || Trim(line).empty()) continue;
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(Trim(cell));
    rows.emplace_back(number, std::move(cells));
  }
  return rows;
}

double Number(const std::string& text, const std::string& where) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) {
    throw MapError(where + ": not a number: '" + text + "'");
  }
  return v;
}

NodeId NodeIndex(const std::string& text, const std::string& where, int num_nodes) {
  const double v = Number(text, where);
  if (v != std::floor(v) || v < 0 || v >= num_nodes) {
    throw MapError(where + ": '" + text + "' is not a node id (0.." +
                   std::to_string(num_nodes - 1) + ")");
  }
  return static_cast<NodeId>(v);
}

}  // namespace

bool DrpMapIsPlanar(const std::string& map_name) {
  for (const char* m : kPlanarMaps) {
    if (map_name == m) return true;
  }
  return false;
}

Map LoadDrpMap(const std::string& dir, const std::string& name, double step_length) {
  Map map;
  map.name = name.empty() ? std::filesystem::path(dir).filename().string() : name;
  if (map.name.empty()) map.name = std::filesystem::path(dir).parent_path().filename().string();
  const bool planar = DrpMapIsPlanar(map.name);
  const std::string node_path = dir + "/node.csv";
  const std::string edge_path = dir + "/edge.csv";
  auto graph = std::make_shared<Graph>(step_length);
  for (const auto& [line, cells] : ReadCsv(node_path)) {
    const std::string where = node_path + ": line " + std::to_string(line);
    if (cells.size() < 3) throw MapError(where + ": expected id,x,y");
    double x = Number(cells[1], where), y = Number(cells[2], where);
    if (!planar) {
      x *= kLonLatScale;
      y *= kLonLatScale;
    }
    Node n;
    n.x = PythonRound2(x);
    n.y = PythonRound2(y);
    n.name = std::to_string(graph->NumNodes());
    map.file_ids.push_back(n.name);
    graph->AddNode(n);
  }
  if (graph->NumNodes() == 0) throw MapError(node_path + ": no nodes");
  for (const auto& [line, cells] : ReadCsv(edge_path)) {
    const std::string where = edge_path + ": line " + std::to_string(line);
    if (cells.size() < 2) throw MapError(where + ": expected from,to");
    const NodeId u = NodeIndex(cells[0], where, graph->NumNodes());
    const NodeId v = NodeIndex(cells[1], where, graph->NumNodes());
    if (u == v) throw MapError(where + ": self loop on node " + cells[0]);
    if (graph->Adjacent(u, v)) continue;  // the environment's graph is simple: a repeat is one edge
    const Node &p = graph->node(u), &q = graph->node(v);
    const double dx = p.x - q.x, dy = p.y - q.y;
    const double cost = std::sqrt(dx * dx + dy * dy);
    if (!(cost > 0)) {
      throw MapError(where + ": nodes " + cells[0] + " and " + cells[1] + " coincide");
    }
    graph->AddEdge(u, v, cost);
  }
  nlohmann::json meta = {{"source", "drp " + map.name},
                         {"layout", planar ? "drp: coordinates rounded to 2 decimals"
                                           : "drp: coordinates x 1e5, rounded to 2 decimals"},
                         {"cost", "euclidean length between the rounded points"},
                         {"licence", "MIT, Copyright (c) 2023 Shiyao DING (see maps/LICENSE.drp)"}};
  map.metadata_json = meta.dump();
  map.source = dir;
  map.graph = std::move(graph);
  return map;
}

Map LoadDrpMapNamed(const std::string& maps_dir, const std::string& map_name, double step_length) {
  return LoadDrpMap(maps_dir + "/" + map_name, map_name, step_length);
}

}  // namespace skylane
