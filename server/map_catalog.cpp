#include "server/map_catalog.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "common/core/file_read.h"
#include "common/maps/map_file.h"

namespace skylane::server {
namespace fs = std::filesystem;

bool IsPlainMapName(const std::string& name) {
  if (name.empty() || name.size() > kMaxMapNameLength) return false;
  if (!std::isalnum(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (!(std::isalnum(u) || c == '-' || c == '_' || c == '.')) return false;
  }
  return name.find("..") == std::string::npos;
}

MapCatalog::MapCatalog(const std::string& dir, uint64_t max_file_bytes)
    : max_file_bytes_(max_file_bytes) {
  std::error_code ec;
  const fs::path canonical = fs::canonical(dir, ec);
  if (ec || !fs::is_directory(canonical, ec)) {
    spdlog::warn("maps folder {} not found: clients can name no map", dir);
    return;
  }
  dir_ = canonical.string();
  for (const auto& entry : fs::directory_iterator(canonical, ec)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() == ".json" && IsPlainMapName(stem)) names_.push_back(stem);
  }
  std::sort(names_.begin(), names_.end());
}

Map MapCatalog::LoadForClient(const std::string& name) const {
  if (!IsPlainMapName(name)) {
    throw MapRequestError(
        "a map is named by a plain name (letters, digits, '.', '-', '_'; no "
        "path): ask ListRooms/Welcome.maps for the names");
  }
  const std::string unknown = "unknown map '" + name + "'";
  if (dir_.empty()) throw MapRequestError(unknown);
  std::error_code ec;
  const fs::path resolved = fs::canonical(fs::path(dir_) / (name + ".json"), ec);
  if (ec) throw MapRequestError(unknown);
  const std::string r = resolved.string();
  if (r.size() <= dir_.size() || r.compare(0, dir_.size(), dir_) != 0 || r[dir_.size()] != '/') {
    spdlog::warn("map '{}' resolves outside the maps folder; refused", name);
    throw MapRequestError(unknown);
  }
  // The one safe read (common/core/file_read.h): non-blocking open, a regular file only, the size
  // checked first. FollowLinks::kNo: the resolved path has no symlink left, so one appearing now
  // is refused. The client is told why in words that name no server path.
  std::string text;
  try {
    text = ReadRegularFile(r, max_file_bytes_, "map file", FollowLinks::kNo);
  } catch (const FileReadError& e) {
    switch (e.problem()) {
      case FileReadProblem::kNotRegular:
        spdlog::warn("map '{}' is not a regular file; refused", name);
        break;
      case FileReadProblem::kTooLarge:
        throw MapRequestError("map '" + name + "' is larger than the server's limit of " +
                              std::to_string(max_file_bytes_) + " bytes");
      case FileReadProblem::kCannotOpen:
        break;
      case FileReadProblem::kReadFailed:
        spdlog::warn("map '{}' cannot be read: {}", name, e.what());
        break;
    }
    throw MapRequestError(unknown);
  }
  try {
    return ParseMap(text, name);
  } catch (const std::exception& e) {
    spdlog::warn("map '{}' cannot be parsed: {}", name, e.what());
    throw MapRequestError("map '" + name + "' is not a valid map file");
  }
}

}  // namespace skylane::server
