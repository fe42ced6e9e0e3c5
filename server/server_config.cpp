#include "server/server_config.h"

#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <type_traits>

#include "common/core/file_read.h"
#include "common/core/graph.h"
#include "common/maps/json_input.h"

namespace skylane::server {
namespace {

using nlohmann::json;

constexpr uint64_t kMaxConfigFileBytes = uint64_t{16} << 20;  // refused before it is read

[[noreturn]] void Fail(const std::string& source, const std::string& entry,
                       const std::string& what) {
  throw std::runtime_error(source + ": " + entry + ": " + what);
}

void CheckKeys(const json& obj, const std::set<std::string>& allowed, const std::string& source,
               const std::string& entry) {
  if (!obj.is_object()) Fail(source, entry, "expected an object, got " + obj.dump());
  for (const auto& [key, value] : obj.items()) {
    if (!allowed.count(key)) Fail(source, entry + "." + key, "unknown key");
  }
}

// An integer field takes a JSON integer within T's range only: nlohmann's get<int>() would cast
// 2.4e105 (undefined behaviour), truncate 0.5 and wrap -1 or 70000 without a word.
template <typename T>
bool FitsInteger(const json& v) {
  using Limits = std::numeric_limits<T>;
  if (v.is_number_unsigned()) return v.get<uint64_t>() <= static_cast<uint64_t>(Limits::max());
  if (!v.is_number_integer()) return false;
  const int64_t x = v.get<int64_t>();
  if constexpr (Limits::is_signed) {
    return x >= static_cast<int64_t>(Limits::min()) && x <= static_cast<int64_t>(Limits::max());
  } else {
    return x >= 0 && static_cast<uint64_t>(x) <= static_cast<uint64_t>(Limits::max());
  }
}

template <typename T>
void Read(const json& obj, const char* key, T& out, const std::string& source,
          const std::string& entry) {
  if (!obj.contains(key)) return;
  const json& v = obj.at(key);
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!FitsInteger<T>(v)) {
      Fail(source, entry + "." + key,
           "bad value " + Excerpt(v) + " (expected an integer in " +
               std::to_string(std::numeric_limits<T>::min()) + ".." +
               std::to_string(std::numeric_limits<T>::max()) + ")");
    }
    out = v.is_number_unsigned() ? static_cast<T>(v.get<uint64_t>())
                                 : static_cast<T>(v.get<int64_t>());
  } else {
    try {
      out = v.get<T>();
    } catch (const json::exception& e) {
      Fail(source, entry + "." + key, "bad value " + v.dump() + " (" + e.what() + ")");
    }
  }
}

// A room's fixed task ("starts"/"goals"): an array of integer node ids in [0, kMaxNodes). 0.5 is
// refused, not truncated; 1e300 or -1 is refused before any cast.
void ReadNodeIds(const json& obj, const char* key, std::vector<NodeId>& out,
                 const std::string& source, const std::string& entry) {
  if (!obj.contains(key)) return;
  const json& a = obj.at(key);
  const std::string where = entry + "." + key;
  if (!a.is_array())
    Fail(source, where, "expected an array of node ids, got " + a.dump().substr(0, 80));
  out.clear();
  for (size_t i = 0; i < a.size(); ++i) {
    const json& v = a[i];
    const std::string at = where + "[" + std::to_string(i) + "]";
    if (!v.is_number_integer()) {
      Fail(source, at, "expected an integer node id, got " + v.dump());
    }
    if (!FitsInteger<NodeId>(v) || v.get<int64_t>() < 0 || v.get<int64_t>() >= kMaxNodes) {
      Fail(source, at, "node id " + v.dump() + " outside 0.." + std::to_string(kMaxNodes - 1));
    }
    out.push_back(v.get<NodeId>());
  }
}

}  // namespace

RoomSpec DefaultRoom() { return RoomSpec{}; }

ServerConfig ParseServerConfig(const std::string& text, const std::string& source,
                               ServerConfig cfg) {
  // Deeper documents are refused by a linear scan before parsing, as map and scenario files are:
  // a 100,000-level config once cost a full parse into a DOM as deep (and the error texts below
  // dump values recursively).
  if (const int depth = JsonDepth(text); depth > kMaxJsonDepth) {
    Fail(source, "<root>",
         "nesting " + std::to_string(depth) + " levels deep, more than the limit of " +
             std::to_string(kMaxJsonDepth));
  }
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    Fail(source, "<root>", std::string("invalid JSON: ") + e.what());
  }
  CheckKeys(root,
            {"name", "host", "port", "maps_dir", "busy_poll_us", "io_threads", "drain_seconds",
             "limits", "rooms", "http", "metrics"},
            source, "<root>");
  Read(root, "drain_seconds", cfg.drain_seconds, source, "<root>");
  Read(root, "name", cfg.name, source, "<root>");
  Read(root, "host", cfg.host, source, "<root>");
  Read(root, "port", cfg.port, source, "<root>");
  Read(root, "maps_dir", cfg.maps_dir, source, "<root>");
  Read(root, "busy_poll_us", cfg.busy_poll_us, source, "<root>");
  Read(root, "io_threads", cfg.io_threads, source, "<root>");
  if (root.contains("limits")) {
    const json& l = root["limits"];
    CheckKeys(
        l,
        {"max_frame_size", "max_connections", "max_rooms", "max_drones_per_room", "step_timeout_ms",
         "handshake_timeout_ms", "max_queued_bytes", "drone_max_queued_bytes", "max_bad_frames",
         "max_map_file_bytes", "idle_timeout_ms", "frame_timeout_ms", "min_frame_bytes_per_s",
         "max_buffered_bytes", "max_rooms_per_client", "room_idle_close_ms", "evict_after_timeouts",
         "max_policy_bytes"},
        source, "limits");
    Read(l, "max_frame_size", cfg.max_frame_size, source, "limits");
    Read(l, "max_connections", cfg.max_connections, source, "limits");
    Read(l, "max_rooms", cfg.max_rooms, source, "limits");
    Read(l, "max_drones_per_room", cfg.max_drones_per_room, source, "limits");
    Read(l, "step_timeout_ms", cfg.step_timeout_ms, source, "limits");
    Read(l, "handshake_timeout_ms", cfg.handshake_timeout_ms, source, "limits");
    Read(l, "max_queued_bytes", cfg.max_queued_bytes, source, "limits");
    Read(l, "max_bad_frames", cfg.max_bad_frames, source, "limits");
    Read(l, "max_map_file_bytes", cfg.max_map_file_bytes, source, "limits");
    Read(l, "drone_max_queued_bytes", cfg.drone_max_queued_bytes, source, "limits");
    Read(l, "idle_timeout_ms", cfg.idle_timeout_ms, source, "limits");
    Read(l, "frame_timeout_ms", cfg.frame_timeout_ms, source, "limits");
    Read(l, "min_frame_bytes_per_s", cfg.min_frame_bytes_per_s, source, "limits");
    Read(l, "max_buffered_bytes", cfg.max_buffered_bytes, source, "limits");
    Read(l, "max_rooms_per_client", cfg.max_rooms_per_client, source, "limits");
    Read(l, "room_idle_close_ms", cfg.room_idle_close_ms, source, "limits");
    Read(l, "evict_after_timeouts", cfg.evict_after_timeouts, source, "limits");
    Read(l, "max_policy_bytes", cfg.max_policy_bytes, source, "limits");
    if (cfg.min_frame_bytes_per_s == 0) Fail(source, "limits.min_frame_bytes_per_s", "must be > 0");
  }
  if (root.contains("http")) {
    const json& h = root["http"];
    CheckKeys(
        h,
        {"port", "host", "viewer_dir", "replay_dir", "max_connections", "max_request_bytes",
         "idle_timeout_ms", "viewer_max_queued_bytes", "max_replay_bytes", "max_history_bytes",
         "max_viewer_recordings", "max_viewer_recording_bytes", "max_replay_streams"},
        source, "http");
    Read(h, "port", cfg.http.port, source, "http");
    Read(h, "host", cfg.http.host, source, "http");
    Read(h, "viewer_dir", cfg.http.viewer_dir, source, "http");
    Read(h, "replay_dir", cfg.http.replay_dir, source, "http");
    Read(h, "max_connections", cfg.http.max_connections, source, "http");
    Read(h, "max_request_bytes", cfg.http.max_request_bytes, source, "http");
    Read(h, "idle_timeout_ms", cfg.http.idle_timeout_ms, source, "http");
    Read(h, "viewer_max_queued_bytes", cfg.http.viewer_max_queued_bytes, source, "http");
    Read(h, "max_replay_bytes", cfg.http.max_replay_bytes, source, "http");
    Read(h, "max_viewer_recordings", cfg.http.max_viewer_recordings, source, "http");
    Read(h, "max_viewer_recording_bytes", cfg.http.max_viewer_recording_bytes, source, "http");
    Read(h, "max_replay_streams", cfg.http.max_replay_streams, source, "http");
    Read(h, "max_history_bytes", cfg.http.max_history_bytes, source, "http");
    if (cfg.http.port < -1 || cfg.http.port > 65535) {
      Fail(source, "http.port",
           "must be -1 (off) or 0..65535, got " + std::to_string(cfg.http.port));
    }
  }
  if (root.contains("metrics")) {
    const json& m = root["metrics"];
    CheckKeys(m, {"port", "host"}, source, "metrics");
    Read(m, "port", cfg.metrics.port, source, "metrics");
    Read(m, "host", cfg.metrics.host, source, "metrics");
    if (cfg.metrics.port < -1 || cfg.metrics.port > 65535) {
      Fail(source, "metrics.port",
           "must be -1 (off) or 0..65535, got " + std::to_string(cfg.metrics.port));
    }
  }
  if (root.contains("rooms")) {
    if (!root["rooms"].is_array()) Fail(source, "rooms", "expected an array");
    cfg.rooms.clear();
    cfg.record.clear();
    int i = 0;
    for (const json& r : root["rooms"]) {
      const std::string entry = "rooms[" + std::to_string(i++) + "]";
      CheckKeys(r,
                {"name", "map", "num_drones", "seed", "vanish_at_goal", "on_collision", "max_steps",
                 "step_timeout_ms", "max_episodes", "rules", "drp_collision", "starts", "goals",
                 "record", "mode", "order_rate", "depots", "order_deadline"},
                source, entry);
      RoomSpec spec;
      Read(r, "name", spec.name, source, entry);
      Read(r, "map", spec.map, source, entry);
      Read(r, "num_drones", spec.num_drones, source, entry);
      Read(r, "seed", spec.seed, source, entry);
      Read(r, "vanish_at_goal", spec.vanish_at_goal, source, entry);
      std::string mode = ToString(spec.on_collision);
      Read(r, "on_collision", mode, source, entry);
      try {
        spec.on_collision = ParseCollisionMode(mode);
      } catch (const std::exception& e) {
        Fail(source, entry + ".on_collision", e.what());
      }
      Read(r, "max_steps", spec.max_steps, source, entry);
      Read(r, "step_timeout_ms", spec.step_timeout_ms, source, entry);
      Read(r, "max_episodes", spec.max_episodes, source, entry);
      std::string rules = ToString(spec.rules);
      Read(r, "rules", rules, source, entry);
      std::string drp_collision = ToString(spec.drp_collision);
      Read(r, "drp_collision", drp_collision, source, entry);
      try {
        spec.rules = ParseRuleSet(rules);
      } catch (const std::exception& e) {
        Fail(source, entry + ".rules", e.what());
      }
      try {
        spec.drp_collision = ParseDrpCollision(drp_collision);
      } catch (const std::exception& e) {
        Fail(source, entry + ".drp_collision", e.what());
      }
      // Named by the room once its name is known: "rooms[0] (a).starts[1]".
      const std::string room = spec.name.empty() ? entry : entry + " (" + spec.name + ")";
      ReadNodeIds(r, "starts", spec.starts, source, room);
      ReadNodeIds(r, "goals", spec.goals, source, room);
      std::string episode_mode = "one-shot";
      Read(r, "mode", episode_mode, source, entry);
      if (episode_mode != "one-shot" && episode_mode != "lifelong") {
        Fail(source, entry + ".mode",
             "unknown mode '" + episode_mode + "' (expected one-shot or lifelong)");
      }
      spec.lifelong = episode_mode == "lifelong";
      for (const char* key : {"order_rate", "depots", "order_deadline"}) {
        if (r.contains(key) && !spec.lifelong) {
          Fail(source, entry + "." + key, "is for lifelong rooms (\"mode\": \"lifelong\")");
        }
      }
      Read(r, "order_rate", spec.order_rate, source, entry);
      if (!(spec.order_rate > 0 && spec.order_rate <= 1e6)) {
        Fail(source, entry + ".order_rate",
             "must be in (0, 1e6] orders per 1,000 steps, got " + std::to_string(spec.order_rate));
      }
      ReadNodeIds(r, "depots", spec.depots, source, room);
      Read(r, "order_deadline", spec.order_deadline, source, entry);
      if (spec.order_deadline < 0) {
        Fail(source, entry + ".order_deadline",
             "must be >= 0, got " + std::to_string(spec.order_deadline));
      }
      if (spec.name.empty()) Fail(source, entry + ".name", "must not be empty");
      if (spec.num_drones < 1) {
        Fail(source, entry + ".num_drones", "must be >= 1, got " + std::to_string(spec.num_drones));
      }
      if (spec.max_steps < 0) {
        Fail(source, entry + ".max_steps", "must be >= 0, got " + std::to_string(spec.max_steps));
      }
      if (r.contains("record")) {
        std::string path;
        Read(r, "record", path, source, entry);
        if (path.empty()) Fail(source, entry + ".record", "must name a replay file");
        cfg.record[spec.name] = path;
      }
      cfg.rooms.push_back(spec);
    }
  }
  return cfg;
}

ServerConfig LoadServerConfig(const std::string& path, ServerConfig base) {
  return ParseServerConfig(ReadRegularFile(path, kMaxConfigFileBytes, "config file"), path,
                           std::move(base));
}

}  // namespace skylane::server
