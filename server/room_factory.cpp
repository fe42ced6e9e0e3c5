#include "server/room_factory.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>

#include "common/core/graph.h"
#include "common/drp/drp_episode.h"
#include "common/drp/drp_map.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"

namespace skylane::server {

namespace {

constexpr char kDrpKey[] = "drp/";  // MapKey prefix of DRP map folders

// A DRP map folder maps_dir/drp/NAME (NAME is a plain name); the error names no path.
Map LoadDrpRoomMap(const std::string& maps_dir, const std::string& name) {
  try {
    return LoadDrpMapNamed(maps_dir + "/drp", name);
  } catch (const std::exception& e) {
    spdlog::warn("DRP map '{}' cannot be loaded: {}", name, e.what());
    throw MapRequestError("unknown or unreadable DRP map '" + name +
                          "' (DRP rooms name a map_NAME folder of the server's maps/drp)");
  }
}

}  // namespace

RoomFactory::RoomFactory(const ServerConfig& config)
    : config_(config), catalog_(config.maps_dir, config.max_map_file_bytes) {}

std::string RoomFactory::MapKey(const RoomSpec& spec) {
  return spec.rules == RuleSetKind::kDrp ? kDrpKey + spec.map : spec.map;
}

const RoomFactory::LoadedMap* RoomFactory::Cached(const RoomSpec& spec) const {
  const auto it = maps_.find(MapKey(spec));
  return it == maps_.end() ? nullptr : &it->second;
}

RoomFactory::LoadedMap RoomFactory::Load(const RoomSpec& spec, bool from_client) const {
  LoadedMap loaded;
  if (spec.rules == RuleSetKind::kDrp) {
    loaded.map = LoadDrpRoomMap(config_.maps_dir, spec.map);
    loaded.default_max_steps = DrpConfig{}.time_limit;
    return loaded;
  }
  if (from_client) {
    loaded.map = catalog_.LoadForClient(spec.map);
  } else {
    std::string path = config_.maps_dir + "/" + spec.map + ".json";
    if (!std::filesystem::exists(path)) path = ResolveMapPath(spec.map);
    loaded.map = LoadMap(path);
  }
  loaded.default_max_steps = DefaultMaxSteps(ShortestPaths(loaded.map.graph));  // CPU-heavy
  return loaded;
}

const RoomFactory::LoadedMap& RoomFactory::Insert(const RoomSpec& spec, LoadedMap loaded) {
  const std::string key = MapKey(spec);
  auto it = maps_.find(key);
  if (it == maps_.end()) {
    spdlog::info("loaded map {} ({} nodes, {} edges)", key, loaded.map.graph->NumNodes(),
                 loaded.map.graph->NumEdges());
    it = maps_.emplace(key, std::move(loaded)).first;
  }
  return it->second;
}

std::unique_ptr<Room> RoomFactory::Make(boost::asio::io_context& io, RoomSpec spec,
                                        const LoadedMap& loaded, ParticipantId creator,
                                        wire::ErrorCode& code, std::string& error) const {
  const int nodes = loaded.map.graph->NumNodes();
  if (spec.num_drones < 1 || spec.num_drones > nodes ||
      spec.num_drones > static_cast<int>(config_.max_drones_per_room)) {
    code = wire::BAD_ROOM_CONFIG;
    error = "num_drones " + std::to_string(spec.num_drones) + " must be in 1.." +
            std::to_string(std::min<int>(nodes, config_.max_drones_per_room)) + " for map '" +
            spec.map + "'";
    return nullptr;
  }
  if (spec.max_steps < 0 || spec.max_steps > kMaxEpisodeSteps) {
    code = wire::BAD_ROOM_CONFIG;
    error = "max_steps must be in 0.." + std::to_string(kMaxEpisodeSteps) +
            " (0 = the map's default), got " + std::to_string(spec.max_steps);
    return nullptr;
  }
  if (!spec.starts.empty() || !spec.goals.empty()) {
    std::string bad;
    if (spec.rules != RuleSetKind::kDrp) {
      bad = "starts/goals (a fixed task) are for DRP rooms only";
    } else if (spec.starts.size() != static_cast<size_t>(spec.num_drones) ||
               spec.goals.size() != static_cast<size_t>(spec.num_drones)) {
      bad = std::to_string(spec.starts.size()) + " starts and " +
            std::to_string(spec.goals.size()) + " goals for " + std::to_string(spec.num_drones) +
            " drones";
    }
    for (const auto* list : {&spec.starts, &spec.goals}) {
      for (NodeId v : *list) {
        if (bad.empty() && (v < 0 || v >= nodes)) {
          bad = "node " + std::to_string(v) + " of starts/goals is out of range 0.." +
                std::to_string(nodes - 1);
        }
      }
    }
    if (!bad.empty()) {
      code = wire::BAD_ROOM_CONFIG;
      error = bad;
      return nullptr;
    }
  }
  if (spec.lifelong) {
    std::string bad;
    if (spec.rules != RuleSetKind::kSkylane) bad = "lifelong rooms run skylane rules only";
    if (bad.empty() && !(spec.order_rate > 0 && spec.order_rate <= 1e6)) {
      bad = "order_rate must be in (0, 1e6] orders per 1,000 steps, got " +
            std::to_string(spec.order_rate);
    }
    if (bad.empty() && spec.order_deadline < 0) bad = "order_deadline must be >= 0";
    for (NodeId v : spec.depots) {
      if (bad.empty() && (v < 0 || v >= nodes)) {
        bad = "depot " + std::to_string(v) + " is out of range 0.." + std::to_string(nodes - 1);
      }
    }
    if (bad.empty() && spec.depots.size() > static_cast<size_t>(nodes)) bad = "too many depots";
    if (!bad.empty()) {
      code = wire::BAD_ROOM_CONFIG;
      error = bad;
      return nullptr;
    }
    if (spec.max_steps == 0) spec.max_steps = kDefaultLifelongHorizon;
  }
  if (spec.max_steps == 0) spec.max_steps = loaded.default_max_steps;
  if (spec.step_timeout_ms == 0) spec.step_timeout_ms = config_.step_timeout_ms;
  Room::Options options;
  options.evict_after_timeouts = config_.evict_after_timeouts;
  options.max_policy_bytes = config_.max_policy_bytes;
  options.creator = creator;
  // The world checks the rest of the configuration (DRP settings and the like); a refusal there
  // is the client's bad config, never an internal error, and leaves no room behind.
  std::unique_ptr<Room> room;
  try {
    room = std::make_unique<Room>(io, spec, loaded.map, options);
  } catch (const std::invalid_argument& e) {
    code = wire::BAD_ROOM_CONFIG;
    error = std::string("room config refused: ") + e.what();
    return nullptr;
  }
  spdlog::info(
      "room {} created: rules {}, map {}, {} drones, seed {}, vanish_at_goal {}, on_collision {}, "
      "max_steps {}, step timeout {} ms, max episodes {}",
      spec.name, ToString(spec.rules), spec.map, spec.num_drones, spec.seed, spec.vanish_at_goal,
      ToString(spec.on_collision), spec.max_steps, spec.step_timeout_ms,
      spec.max_episodes == 0 ? std::string("unlimited") : std::to_string(spec.max_episodes));
  return room;
}

std::vector<std::string> RoomFactory::MapNames() const {
  std::vector<std::string> names = catalog_.names();
  for (const auto& [name, loaded] : maps_) {
    if (IsPlainMapName(name) &&
        !std::binary_search(catalog_.names().begin(), catalog_.names().end(), name)) {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace skylane::server
