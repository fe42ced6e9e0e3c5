// PNG export of an SVG picture: rasterised by headless Chromium (Debian's `chromium`, installed by
// scripts/setup.sh), run without a shell; the first frame of an animation.
#pragma once

#include <string>

namespace skylane {

// Writes `png_path` from the SVG text `svg` (width x height pixels). Throws std::runtime_error
// naming the file when Chromium is missing or fails.
void WritePngWithChromium(const std::string& svg, const std::string& png_path, int width,
                          int height);

}  // namespace skylane
