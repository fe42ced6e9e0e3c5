// skylane-drp: the DRP environment's rules in C++: replay recordings of the reference, score the
// challenge's problems.
#include <CLI/CLI.hpp>
#include <iostream>

#include "recording.h"
#include "replay.h"

int main(int argc, char** argv) {
  CLI::App app{"skylane-drp: the DRP environment's rules (docs/DRP.md): replay, score"};
  app.require_subcommand(1);

  auto* replay = app.add_subcommand(
      "replay", "Replay recorded episodes (JSON lines, .gz or plain) and compare every field");
  std::string recording;
  std::string maps_dir;
  double tolerance = 1e-6;
  replay->add_option("file", recording, "the recording (FILE.jsonl or FILE.jsonl.gz)")->required();
  replay->add_option("--maps", maps_dir, "folder holding map_NAME/{node,edge}.csv folders")
      ->required();
  replay->add_option("--tolerance", tolerance, "largest difference of two equal floats")
      ->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  try {
    if (replay->parsed()) {
      const auto lines = skylane::drp::ReadJsonLines(recording);
      const auto report = skylane::drp::Replay(lines, maps_dir, tolerance);
      if (!report.first_difference.empty()) {
        std::cout << report.identical << "/" << report.episodes
                  << " episodes identical before the first difference\n"
                  << "first difference: " << report.first_difference << "\n";
        return 1;
      }
      std::cout << report.identical << "/" << report.episodes << " episodes identical ("
                << report.steps << " steps)\n";
      return report.episodes > 0 ? 0 : 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "skylane-drp: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
