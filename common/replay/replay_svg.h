// Draws a recorded episode as SVG: the map from its coordinates (edge lengths in steps), the
// drones' starts and goals and their flown paths, or a self-contained animation (SMIL).
#pragma once

#include <string>

#include "common/replay/replay.h"

namespace skylane {

struct SvgOptions {
  int width = 900;
  int height = 640;
  bool animate = false;  // drones move along their edges, one step per step_seconds
  double step_seconds = 0.25;
  bool label_steps = true;  // each edge's length in steps at its middle
};

// Throws std::invalid_argument when `episode` is not in the replay.
std::string RenderEpisodeSvg(const Replay& replay, int episode, const SvgOptions& options = {});

}  // namespace skylane
