// skylane-replay (check / info of replay files) and skylane-render (SVG pictures and animations
// of recorded episodes): one source, the binary's name picks the default command.
#include <CLI/CLI.hpp>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

#include "common/replay/replay_check.h"
#include "common/replay/replay_reader.h"
#include "common/replay/replay_svg.h"
#include "png_export.h"

namespace skylane {
namespace {

int Render(const std::string& file, const std::string& out, int episode, bool animate,
           double step_seconds, int width, int height) {
  const Replay replay = ReadReplay(file);
  SvgOptions o;
  o.animate = animate;
  o.step_seconds = step_seconds;
  o.width = width;
  o.height = height;
  const std::string svg = RenderEpisodeSvg(replay, episode, o);
  auto ends_with = [&](const char* ext) {
    const std::size_t n = std::strlen(ext);
    return out.size() >= n && out.compare(out.size() - n, n, ext) == 0;
  };
  if (ends_with(".png")) {
    WritePngWithChromium(svg, out, width, height);  // the first frame when animated
  } else if (ends_with(".svg")) {
    std::ofstream f(out, std::ios::trunc);
    f << svg;
    if (!f) throw std::runtime_error(out + ": cannot write");
  } else {
    throw std::invalid_argument("-o " + out + ": write .svg or .png");
  }
  std::cerr << "wrote " << out << " (episode " << episode << " of " << replay.episodes.size()
            << ", " << (animate ? "animated" : "still") << ")\n";
  return 0;
}

int Check(const std::string& file) {
  const Replay replay = ReadReplay(file);
  const ReplayCheck c = CheckReplay(replay);
  std::cout << file << ": " << replay.header.map << " (" << replay.header.graph->NumNodes()
            << " nodes), policy " << replay.header.policy << ", " << c.identical << "/"
            << c.episodes << " episodes identical, " << c.steps << " steps replayed\n";
  if (!c.ok()) {
    std::cout << "first difference: " << c.first_diff << "\n";
    return 1;
  }
  return 0;
}

int Main(int argc, char** argv) {
  const char* base = std::strrchr(argv[0], '/');
  const bool render_only = std::strcmp(base ? base + 1 : argv[0], "skylane-render") == 0;
  std::string file, out = "episode.svg";
  int episode = 0, width = 900, height = 640;
  bool animate = false;
  double step_seconds = 0.25;
  if (render_only) {
    CLI::App app{
        "skylane-render: draw a recorded episode (skylane-eval --record) as SVG or PNG (PNG: "
        "rasterised by headless chromium)"};
    app.add_option("file", file, "Replay file (skylane.replay.v1)")->required();
    app.add_option("-o,--out", out, "Output .svg or .png");
    app.add_option("--episode", episode, "Index of the episode in the file (0 = the first)");
    app.add_flag("--animate", animate, "A self-contained animated SVG (drones move step by step)");
    app.add_option("--step-seconds", step_seconds, "Seconds per step when animated");
    app.add_option("--width", width, "Picture width");
    app.add_option("--height", height, "Picture height");
    CLI11_PARSE(app, argc, argv);
    return Render(file, out, episode, animate, step_seconds, width, height);
  }
  CLI::App app{"skylane-replay: check and draw replay files (docs/REPLAY.md)"};
  app.require_subcommand(1);
  CLI::App* check = app.add_subcommand(
      "check", "Replay every episode through the World; exit 1 naming the first difference");
  check->add_option("file", file, "Replay file")->required();
  CLI::App* render = app.add_subcommand("render", "The same as skylane-render");
  render->add_option("file", file, "Replay file")->required();
  render->add_option("-o,--out", out, "Output .svg or .png");
  render->add_option("--episode", episode, "Index of the episode in the file");
  render->add_flag("--animate", animate, "Animated SVG");
  render->add_option("--step-seconds", step_seconds, "Seconds per step when animated");
  CLI11_PARSE(app, argc, argv);
  if (check->parsed()) return Check(file);
  return Render(file, out, episode, animate, step_seconds, width, height);
}

}  // namespace
}  // namespace skylane

int main(int argc, char** argv) {
  try {
    return skylane::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
