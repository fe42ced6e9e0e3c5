// The server's settings: listen address, limits, and the rooms it hosts (flags or a JSON file).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "proto/frame_codec.h"

namespace skylane::server {

struct RoomSpec {
  std::string name = "default";
  std::string map = "near-grid9";
  int num_drones = 3;
  uint64_t seed = 1;
  bool vanish_at_goal = true;
  CollisionMode on_collision = CollisionMode::kEndEpisode;
  int max_steps = 0;             // 0 = DefaultMaxSteps of the map
  uint32_t step_timeout_ms = 0;  // 0 = the server's step_timeout_ms
  uint64_t max_episodes = 0;     // 0 = unlimited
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
  uint64_t max_queued_bytes = 64u << 20;  // per connection; a client that does not read is cut
  uint32_t max_bad_frames = 16;           // invalid messages tolerated per connection
  uint32_t busy_poll_us = 0;    // poll without sleeping this long after each event (0 = never)
  std::vector<RoomSpec> rooms;  // created at start; empty = one default room
};

// The embedded default room: "default" on near-grid9, 3 drones, seed 1.
RoomSpec DefaultRoom();

// Reads a JSON config: {"host":..,"port":..,"limits":{...},"rooms":[{"name":..,"map":..}]}.
// Unknown keys are errors. Throws std::runtime_error naming the file, the entry and the value.
ServerConfig LoadServerConfig(const std::string& path, ServerConfig base = {});
ServerConfig ParseServerConfig(const std::string& text, const std::string& source,
                               ServerConfig base = {});

}  // namespace skylane::server
