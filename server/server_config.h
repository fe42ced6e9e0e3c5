// The server's settings: listen address, limits, and the rooms it hosts (flags or a JSON file).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "proto/frame_codec.h"
#include "proto/room_spec.h"

namespace skylane::server {

using skylane::RoomSpec;

// The browser viewer's HTTP and WebSocket endpoint (server/http_server.h); off unless a port is
// set.
struct HttpConfig {
  int port = -1;  // -1 = no HTTP endpoint; 0 = pick a free port
  std::string host = "127.0.0.1";
  std::string viewer_dir = SKYLANE_VIEWER_DIR;  // index.html and viewer.js, nothing else is served
  std::string replay_dir;              // GET /replay?path=NAME serves NAME from here ("" = none)
  uint32_t max_connections = 32;       // HTTP and WebSocket connections together
  uint32_t max_request_bytes = 16384;  // request head and body; WebSocket messages in
  uint32_t idle_timeout_ms = 30000;    // HTTP keep-alive; a WebSocket viewer is pinged
  uint64_t viewer_max_queued_bytes = 8u << 20;  // unsent bytes of a viewer; above it: dropped
  uint64_t max_replay_bytes = 64u << 20;        // a larger replay file is refused
  uint64_t max_history_bytes = 4u << 20;  // per room: the running episode kept for late viewers
  uint32_t max_viewer_recordings = 100;   // files viewers may start ({"record":N}) per server run
  uint64_t max_viewer_recording_bytes = 256u << 20;  // all those files together
  uint32_t max_replay_streams = 8;  // GET /replay responses streaming at once (all clients)
  bool probes_only = false;         // serve only /healthz, /readyz and /metrics (the metrics port)
};

// The probes-and-metrics endpoint (/healthz, /readyz, /metrics) on a port of its own; the
// viewer's port serves the same three paths too.
struct MetricsConfig {
  int port = -1;  // -1 = none; 0 = pick a free port
  std::string host = "127.0.0.1";
};

struct ServerConfig {
  std::string name = "skylane-server";
  std::string host = "127.0.0.1";
  uint16_t port = 7415;
  std::string maps_dir = SKYLANE_MAPS_DIR;
  uint32_t max_frame_size = kDefaultMaxFrameSize;
  uint32_t max_connections = 64;
  uint32_t max_rooms = 32;
  uint32_t max_drones_per_room = 64;
  uint32_t step_timeout_ms = 2000;
  uint32_t handshake_timeout_ms = 10000;
  uint64_t max_queued_bytes = 64u << 20;       // per observer/learner connection; a client that
                                               // does not read is cut (SLOW_CONSUMER)
  uint64_t drone_max_queued_bytes = 8u << 20;  // the same for ROLE_DRONE connections
  uint32_t max_bad_frames = 16;                // invalid messages tolerated per connection
  uint64_t max_map_file_bytes = 8u << 20;      // a map a client names is refused above this size
  uint32_t idle_timeout_ms = 30000;   // after Hello: nothing received while in no room, or in a
                                      // room with no episode running (0 = never)
  uint32_t frame_timeout_ms = 10000;  // a frame must be complete this long after its first
                                      // byte, plus its length at min_frame_bytes_per_s
  uint32_t min_frame_bytes_per_s = 1u << 20;
  uint64_t max_buffered_bytes = 256u << 20;  // partial input frames, all connections together
  uint32_t max_rooms_per_client = 2;         // rooms a client may own at once (CreateRoom)
  uint32_t room_idle_close_ms = 60000;       // a client's room with no member is closed after this
  uint32_t evict_after_timeouts = 5;     // consecutive step timeouts that release a client's drones
  uint64_t max_policy_bytes = 4u << 20;  // PolicyUpdate.data limit (only learners may send one)
  uint32_t busy_poll_us = 0;    // poll without sleeping this long after each event (0 = never)
  uint32_t io_threads = 0;      // threads running the io_context (0 = the core count)
  std::vector<RoomSpec> rooms;  // created at start; empty = one default room
  HttpConfig http;
  MetricsConfig metrics;
  uint32_t drain_seconds = 30;  // SIGTERM: how long running episodes may take to finish
  std::map<std::string, std::string> record;  // room name -> replay file ("record" of a room)
};

// The embedded default room: "default" on near-grid9, 3 drones, seed 1.
RoomSpec DefaultRoom();

// Reads a JSON config: {"host":..,"port":..,"drain_seconds":..,"limits":{...},
// "rooms":[{"name":..,"map":..}],"http":{...},"metrics":{"port":..,"host":..}}.
// Unknown keys are errors. Throws std::runtime_error naming the file, the entry and the value.
ServerConfig LoadServerConfig(const std::string& path, ServerConfig base = {});
ServerConfig ParseServerConfig(const std::string& text, const std::string& source,
                               ServerConfig base = {});

}  // namespace skylane::server
