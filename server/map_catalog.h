// The maps a client may name over the wire: plain names of regular files inside the maps folder.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/maps/map.h"

namespace skylane::server {

// A map a client asked for cannot be served. The message names no path and no file content, only
// the requested name when it is a plain name, so it is safe to send on the wire.
class MapRequestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr std::size_t kMaxMapNameLength = 64;
constexpr uint64_t kDefaultMaxMapFileBytes = 8u << 20;

// A plain map name: 1..64 of [A-Za-z0-9._-], starting with a letter or digit, no "..".
bool IsPlainMapName(const std::string& name);

class MapCatalog {
 public:
  // `dir` is canonicalised once here; a missing folder gives an empty catalogue.
  MapCatalog(const std::string& dir, uint64_t max_file_bytes);

  // The names of the "*.json" files found in the folder when the catalogue was built, sorted.
  const std::vector<std::string>& names() const { return names_; }

  // Loads DIR/NAME.json for a client. Thread-safe (reads no mutable state), blocking: run it off
  // the event loop. Refuses a name that is not plain, a file whose resolved path leaves the
  // folder, anything but a regular file, and files larger than the cap (checked before reading).
  // Throws MapRequestError with a message fit for the wire.
  Map LoadForClient(const std::string& name) const;

 private:
  std::string dir_;  // canonical, empty when the folder does not exist
  uint64_t max_file_bytes_;
  std::vector<std::string> names_;
};

}  // namespace skylane::server
