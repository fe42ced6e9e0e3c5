// skylane-map: import the authors' DRP maps, generate seeded maps, and describe map files.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>

#include "common/drp/drp_map.h"
#include "common/maps/map_file.h"
#include "common/maps/map_generator.h"
#include "common/maps/map_import.h"

int main(int argc, char** argv) {
  using namespace skylane;
  CLI::App app{"skylane-map: import, generate and inspect skylane map files"};
  app.require_subcommand(1);

  auto* imp = app.add_subcommand("import-drp", "Import a DRP map folder (node.csv, edge.csv)");
  std::string dir, out, name;
  double step_length = 5.0;
  imp->add_option("DIR", dir, "Folder with node.csv and edge.csv")
      ->required()
      ->check(CLI::ExistingDirectory);
  imp->add_option("-o,--output", out, "Output map file (.json)")->required();
  imp->add_option("--name", name, "Map name (default: folder name)");
  imp->add_option("--step-length", step_length, "Cost units flown per step (authors' speed: 5)")
      ->check(CLI::PositiveNumber);
  bool drp_layout = false;
  imp->add_flag("--drp-layout", drp_layout,
                "Apply the DRP environment's coordinate rule: x 1e5 unless the folder is one of "
                "its planar maps (map_3x3, map_5x4, map_8x5, map_10x6, map_10x8, map_10x10, "
                "map_aoba00, map_aoba01), then round to 2 decimals (docs/DRP.md)");

  auto* gen = app.add_subcommand("generate", "Generate a seeded random map");
  GenerateOptions g;
  std::string kind = "near-grid", gen_out;
  gen->add_option("--kind", kind, "near-grid or road")->check(CLI::IsMember({"near-grid", "road"}));
  gen->add_option("--nodes", g.nodes, "Number of nodes")->check(CLI::Range(2, 10000000));
  gen->add_option("--seed", g.seed, "Seed");
  gen->add_option("--spacing", g.spacing, "Mean distance between neighbouring nodes")
      ->check(CLI::PositiveNumber);
  gen->add_option("--step-length", g.step_length, "Cost units flown per step")
      ->check(CLI::PositiveNumber);
  gen->add_option("-o,--output", gen_out, "Output map file (.json)")->required();

  auto* info = app.add_subcommand("info", "Describe a map file");
  std::string info_path;
  info->add_option("MAP", info_path, "Map file or shipped map name")->required();

  CLI11_PARSE(app, argc, argv);
  try {
    if (*imp) {
      DrpImportOptions o;
      o.step_length = step_length;
      o.name = name;
      Map m = drp_layout ? LoadDrpMap(dir, "", step_length) : ImportDrpMap(dir, o);
      if (drp_layout && !name.empty()) m.name = name;
      SaveMap(m, out);
      std::cout << "wrote " << out << ": " << m.graph->NumNodes() << " nodes, "
                << m.graph->NumEdges() << " edges, step_length " << step_length << "\n";
    } else if (*gen) {
      g.kind = ParseMapKind(kind);
      Map m = GenerateMap(g);
      SaveMap(m, gen_out);
      std::cout << "wrote " << gen_out << ": " << m.graph->NumNodes() << " nodes, "
                << m.graph->NumEdges() << " edges\n";
    } else if (*info) {
      Map m = LoadMap(ResolveMapPath(info_path));
      const Graph& gr = *m.graph;
      int kmin = 1 << 30, kmax = 0;
      double ksum = 0;
      for (const Edge& e : gr.edges()) {
        kmin = std::min(kmin, e.steps);
        kmax = std::max(kmax, e.steps);
        ksum += e.steps;
      }
      std::cout << m.name << " (" << m.source << ")\n  nodes " << gr.NumNodes() << ", edges "
                << gr.NumEdges() << ", max degree " << gr.MaxDegree() << ", step_length "
                << gr.step_length() << "\n  steps per edge: min " << kmin << ", mean "
                << (gr.NumEdges() ? ksum / gr.NumEdges() : 0) << ", max " << kmax << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "skylane-map: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
