// Reading and writing map files (JSON, see docs/MAP_FORMAT.md); errors name the file and entry.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "common/maps/map.h"

namespace skylane {

class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A map file (or a DRP importer's CSV) larger than this is refused before it is read.
constexpr uint64_t kMaxMapFileBytes = uint64_t{64} << 20;

struct MapLoadOptions {
  bool allow_disconnected = false;
};

// Throws MapError with a message "FILE: ENTRY: problem".
Map LoadMap(const std::string& path, const MapLoadOptions& options = {});
Map ParseMap(const std::string& text, const std::string& source,
             const MapLoadOptions& options = {});
std::string SerializeMap(const Map& map);
void SaveMap(const Map& map, const std::string& path);

// The folder of the shipped maps: $SKYLANE_MAPS_DIR when set (installed images), else the
// source tree's maps/ folder.
std::string ShippedMapsDir();

// Resolves a map argument: an existing file path, or the name of a shipped map ("aoba18").
std::string ResolveMapPath(const std::string& name_or_path);

}  // namespace skylane
