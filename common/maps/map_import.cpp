#include "common/maps/map_import.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/core/file_read.h"
#include "common/maps/map_file.h"

namespace skylane {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  return out;
}

double ParseNumber(const std::string& text, const std::string& where) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument("");
    return v;
  } catch (const std::exception&) {
    throw MapError(where + ": not a number: '" + text + "'");
  }
}

std::string ReadFile(const std::string& path) {
  try {
    return ReadRegularFile(path, kMaxMapFileBytes, "DRP map file");
  } catch (const FileReadError& e) {
    throw MapError(e.what());
  }
}

std::vector<std::vector<std::string>> ReadRows(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      header = false;
      continue;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      rows.emplace_back();
      continue;
    }
    rows.push_back(SplitCsv(line));
  }
  return rows;
}

}  // namespace

Map ImportDrpMap(const std::string& dir, const DrpImportOptions& options) {
  const std::string node_path = dir + "/node.csv";
  const std::string edge_path = dir + "/edge.csv";
  const std::string node_csv = ReadFile(node_path);
  const std::string edge_csv = ReadFile(edge_path);
  return ParseDrpMap(node_csv, edge_csv, dir, options);
}

Map ParseDrpMap(const std::string& node_csv, const std::string& edge_csv, const std::string& dir,
                const DrpImportOptions& options) {
  const std::string node_path = dir + "/node.csv";
  const std::string edge_path = dir + "/edge.csv";
  if (!std::isfinite(options.step_length) || !(options.step_length > 0)) {
    throw MapError(dir + ": step_length must be a finite number > 0, got " +
                   std::to_string(options.step_length));
  }
  auto graph = std::make_shared<Graph>(options.step_length);
  Map map;
  map.name = options.name.empty() ? std::filesystem::path(dir).filename().string() : options.name;
  if (map.name.empty()) map.name = std::filesystem::path(dir).parent_path().filename().string();
  const auto nodes = ReadRows(node_csv);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const std::string where = node_path + ": line " + std::to_string(i + 2);
    if (nodes[i].empty()) continue;
    if (nodes[i].size() < 3) throw MapError(where + ": expected at least ID,x,y");
    Node n;
    n.x = ParseNumber(nodes[i][1], where);
    n.y = ParseNumber(nodes[i][2], where);
    n.name = std::to_string(graph->NumNodes());
    if (graph->NumNodes() >= kMaxNodes) {
      throw MapError(where + ": more than the limit of " + std::to_string(kMaxNodes) + " nodes");
    }
    graph->AddNode(n);
    map.file_ids.push_back(n.name);
  }
  if (graph->NumNodes() == 0) throw MapError(node_path + ": no nodes");
  const auto edges = ReadRows(edge_csv);
  for (size_t i = 0; i < edges.size(); ++i) {
    const std::string where = edge_path + ": line " + std::to_string(i + 2);
    if (edges[i].empty()) continue;
    if (edges[i].size() < 2) throw MapError(where + ": expected from,to");
    const double a = ParseNumber(edges[i][0], where), b = ParseNumber(edges[i][1], where);
    // Range and integrality are checked on the double, before any conversion to a node id.
    const double n = graph->NumNodes();
    for (const double x : {a, b}) {
      if (!(x >= 0 && x < n) || x != std::floor(x)) {
        throw MapError(where + ": unknown node in edge " + edges[i][0] + "," + edges[i][1] +
                       " (node ids are the integers 0.." + std::to_string(graph->NumNodes() - 1) +
                       ")");
      }
    }
    const NodeId u = static_cast<NodeId>(a), v = static_cast<NodeId>(b);
    if (u == v) throw MapError(where + ": self loop on node " + edges[i][0]);
    if (graph->Adjacent(u, v)) {
      throw MapError(where + ": duplicate edge " + edges[i][0] + "," + edges[i][1]);
    }
    const Node &p = graph->node(u), &q = graph->node(v);
    const double cost = std::hypot(p.x - q.x, p.y - q.y);
    if (!(cost > 0))
      throw MapError(where + ": nodes " + edges[i][0] + " and " + edges[i][1] + " coincide");
    try {
      graph->AddEdge(u, v, cost);  // checks the steps against kMaxEdgeSteps
    } catch (const std::invalid_argument& x) {
      throw MapError(where + ": " + x.what());
    }
  }
  if (!graph->IsConnected()) throw MapError(dir + ": the imported graph is disconnected");
  nlohmann::json meta = {{"source", "drp " + std::filesystem::path(dir).filename().string()},
                         {"imported_by", "skylane-map import-drp"},
                         {"cost", "euclidean length of the edge"},
                         {"licence", "MIT, Copyright (c) 2023 Shiyao DING (see maps/LICENSE.drp)"}};
  map.metadata_json = meta.dump();
  map.graph = std::move(graph);
  return map;
}

}  // namespace skylane
