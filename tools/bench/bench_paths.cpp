// skylane-bench-paths: time and memory of ShortestPaths (Floyd–Warshall vs lazy per-goal
// Dijkstra) on one generated map, in a fresh process so that the peak RSS is this table's alone.
#include <CLI/CLI.hpp>
#include <chrono>
#include <fstream>
#include <iostream>
#include <string>

#include "common/core/task.h"
#include "common/maps/map_generator.h"
#include "common/paths/shortest_paths.h"

namespace {

// VmRSS or VmHWM of this process in KiB, from /proc/self/status.
long ProcStatusKb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace skylane;
  CLI::App app{"skylane-bench-paths: ShortestPaths build time and memory"};
  int nodes = 1000, goals = 300;
  std::string kind = "road", method = "fw";
  app.add_option("--nodes", nodes, "Generated map size")->check(CLI::Range(2, 1000000));
  app.add_option("--kind", kind, "near-grid or road")->check(CLI::IsMember({"near-grid", "road"}));
  app.add_option("--method", method, "fw or dijkstra")->check(CLI::IsMember({"fw", "dijkstra"}));
  app.add_option("--goals", goals, "Goals whose distance rows are asked for (drones' goals)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);

  GenerateOptions o;
  o.kind = ParseMapKind(kind);
  o.nodes = nodes;
  o.seed = 7;
  auto graph = GenerateMap(o).graph;
  goals = std::min(goals, nodes);
  const Task task = GenerateTask(nodes, goals, 11, 0);
  const long rss0 = ProcStatusKb("VmRSS");
  const long hwm0 = ProcStatusKb("VmHWM");

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  ShortestPaths paths(graph, method == "fw" ? ShortestPaths::Method::kFloydWarshall
                                            : ShortestPaths::Method::kDijkstra);
  const auto t1 = Clock::now();
  long checksum = 0;
  for (NodeId g : task.goals) checksum += paths.Distance(task.starts[0], g);
  const auto t2 = Clock::now();
  const long rss1 = ProcStatusKb("VmRSS");
  const long hwm1 = ProcStatusKb("VmHWM");

  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  std::cout << "{\"nodes\": " << nodes << ", \"edges\": " << graph->NumEdges() << ", \"kind\": \""
            << kind << "\", \"method\": \"" << method << "\", \"goals\": " << goals
            << ", \"build_ms\": " << ms(t0, t1) << ", \"rows_ms\": " << ms(t1, t2)
            << ", \"total_ms\": " << ms(t0, t2) << ", \"rss_added_mib\": " << (rss1 - rss0) / 1024.0
            << ", \"peak_added_mib\": " << (std::max(hwm1, rss1) - std::max(hwm0, rss0)) / 1024.0
            << ", \"checksum\": " << checksum << "}\n";
  return 0;
}
