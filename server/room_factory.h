// Where rooms come from: the loaded maps (beside the map catalogue) and one path from a RoomSpec
// to a Room for every rule set: which map folder, the default episode length, the checks.
#pragma once

#include <boost/asio.hpp>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/maps/map.h"
#include "proto/room_spec.h"
#include "server/map_catalog.h"
#include "server/room.h"
#include "server/server_config.h"
#include "skylane.pb.h"

namespace skylane::server {

class RoomFactory {
 public:
  // A loaded map and the episode length of rooms that name none (max_steps 0).
  struct LoadedMap {
    Map map;
    int default_max_steps = 0;
  };

  explicit RoomFactory(const ServerConfig& config);

  // The cache key of a room's map: its name, or "drp/NAME" for DRP rooms (never a plain name).
  static std::string MapKey(const RoomSpec& spec);
  // The map a room names when it is loaded already, else nullptr.
  const LoadedMap* Cached(const RoomSpec& spec) const;
  // Loads a room's map: a DRP room's folder of maps_dir/drp (with DRP's time limit as the
  // default length), else a map of the catalogue (its shortest paths give the default length).
  // A client (from_client) names a plain catalogue name; the server's own config may also give a
  // path. Touches no member but the read-only configuration and catalogue, so the loader thread
  // may call it. Throws (MapRequestError, with a message fit for the wire, for clients).
  LoadedMap Load(const RoomSpec& spec, bool from_client) const;
  // Keeps a load (on the event loop); the first one stays when two loads raced.
  const LoadedMap& Insert(const RoomSpec& spec, LoadedMap loaded);
  // Checks the spec against its map and the limits (drones, max_steps, a fixed task), fills the
  // defaults and builds the room. On a refusal returns nullptr and sets `code` and `error`.
  std::unique_ptr<Room> Make(boost::asio::io_context& io, RoomSpec spec, const LoadedMap& map,
                             ParticipantId creator, wire::ErrorCode& code,
                             std::string& error) const;

  const MapCatalog& catalog() const { return catalog_; }
  // The catalogue's names and every other plain-named map loaded, sorted.
  std::vector<std::string> MapNames() const;

 private:
  const ServerConfig& config_;
  MapCatalog catalog_;
  std::map<std::string, LoadedMap> maps_;  // by MapKey
};

}  // namespace skylane::server
