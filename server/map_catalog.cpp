#include "server/map_catalog.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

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
  // O_NONBLOCK: opening a FIFO must not wait for a writer; O_NOFOLLOW: the resolved path has no
  // symlink left, so one appearing now is refused.
  const int fd = ::open(r.c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) throw MapRequestError(unknown);
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    spdlog::warn("map '{}' is not a regular file; refused", name);
    throw MapRequestError(unknown);
  }
  if (static_cast<uint64_t>(st.st_size) > max_file_bytes_) {
    throw MapRequestError("map '" + name + "' is larger than the server's limit of " +
                          std::to_string(max_file_bytes_) + " bytes");
  }
  std::string text;
  text.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  text.resize(got);  // a file that shrank while read is parsed as it is (and likely refused)
  try {
    return ParseMap(text, name);
  } catch (const std::exception& e) {
    spdlog::warn("map '{}' cannot be parsed: {}", name, e.what());
    throw MapRequestError("map '" + name + "' is not a valid map file");
  }
}

}  // namespace skylane::server
