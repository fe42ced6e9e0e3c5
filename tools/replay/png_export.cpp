#include "png_export.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace skylane {
namespace fs = std::filesystem;

namespace {

std::string FindChromium() {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (std::size_t pos = 0; pos <= dirs.size();) {
    const auto colon = dirs.find(':', pos);
    const std::string dir =
        dirs.substr(pos, colon == std::string::npos ? std::string::npos : colon - pos);
    for (const char* name : {"chromium", "chromium-browser"}) {
      const fs::path candidate = fs::path(dir.empty() ? "." : dir) / name;
      if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    }
    if (colon == std::string::npos) break;
    pos = colon + 1;
  }
  return "";
}

}  // namespace

void WritePngWithChromium(const std::string& svg, const std::string& png_path, int width,
                          int height) {
  const std::string chromium = FindChromium();
  if (chromium.empty()) {
    throw std::runtime_error(png_path +
                             ": PNG export needs chromium on the PATH (scripts/setup.sh "
                             "installs it); write .svg instead");
  }
  const fs::path dir = fs::temp_directory_path() / ("skylane-render-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path svg_path = dir / "picture.svg";
  {
    std::ofstream f(svg_path, std::ios::trunc);
    f << svg;
    if (!f) throw std::runtime_error(svg_path.string() + ": cannot write");
  }
  const fs::path out = fs::absolute(png_path);
  std::vector<std::string> args = {
      chromium,
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--hide-scrollbars",
      "--user-data-dir=" + (dir / "profile").string(),
      "--window-size=" + std::to_string(width) + "," + std::to_string(height),
      "--screenshot=" + out.string(),
      "file://" + svg_path.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  fs::remove(out);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(png_path + ": cannot start chromium");
  if (pid == 0) {
    // Chromium's chatter is not ours: silence it.
    std::FILE* null = std::fopen("/dev/null", "w");
    if (null) {
      ::dup2(::fileno(null), 1);
      ::dup2(::fileno(null), 2);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(out)) {
    throw std::runtime_error(png_path + ": chromium (" + chromium + ") did not write the PNG");
  }
}

}  // namespace skylane
