// The server's JSON config: rooms and limits are read; mistakes name the file, entry and value.
#include "server/server_config.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "device_inputs.h"
#include "proto/messages.h"

namespace skylane::server {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseServerConfig(text, "rooms.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(ServerConfig, ReadsRoomsAndLimits) {
  const auto cfg = ParseServerConfig(R"({"host": "0.0.0.0", "port": 0,
      "limits": {"max_frame_size": 4096, "step_timeout_ms": 250, "max_connections": 3},
      "rooms": [{"name": "a", "map": "aoba18", "num_drones": 4, "seed": 9,
                 "vanish_at_goal": false, "on_collision": "remove_drones", "max_steps": 300,
                 "step_timeout_ms": 100, "max_episodes": 12},
                {"name": "b"}]})",
                                     "rooms.json");
  EXPECT_EQ(cfg.host, "0.0.0.0");
  EXPECT_EQ(cfg.port, 0);
  EXPECT_EQ(cfg.max_frame_size, 4096u);
  EXPECT_EQ(cfg.step_timeout_ms, 250u);
  EXPECT_EQ(cfg.max_connections, 3u);
  ASSERT_EQ(cfg.rooms.size(), 2u);
  EXPECT_EQ(cfg.rooms[0].map, "aoba18");
  EXPECT_EQ(cfg.rooms[0].num_drones, 4);
  EXPECT_EQ(cfg.rooms[0].seed, 9u);
  EXPECT_FALSE(cfg.rooms[0].vanish_at_goal);
  EXPECT_EQ(cfg.rooms[0].on_collision, CollisionMode::kRemoveDrones);
  EXPECT_EQ(cfg.rooms[0].max_steps, 300);
  EXPECT_EQ(cfg.rooms[0].max_episodes, 12u);
  EXPECT_EQ(cfg.rooms[1].map, DefaultRoom().map);  // defaults fill the rest
  EXPECT_EQ(cfg.rooms[1].num_drones, DefaultRoom().num_drones);
}

TEST(ServerConfig, ErrorsNameFileEntryAndValue) {
  EXPECT_NE(ErrorOf("{").find("rooms.json: <root>: invalid JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"prot": 1})").find("rooms.json: <root>.prot: unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"limits": {"max_frame": 1}})").find("limits.max_frame: unknown key"),
            std::string::npos);
  const std::string mode = ErrorOf(R"({"rooms": [{"name": "a", "on_collision": "explode"}]})");
  EXPECT_NE(mode.find("rooms[0].on_collision"), std::string::npos) << mode;
  EXPECT_NE(mode.find("explode"), std::string::npos) << mode;
  const std::string drones = ErrorOf(R"({"rooms": [{"name": "a", "num_drones": 0}]})");
  EXPECT_NE(drones.find("rooms[0].num_drones: must be >= 1, got 0"), std::string::npos) << drones;
  const std::string type = ErrorOf(R"({"port": "eighty"})");
  EXPECT_NE(type.find("<root>.port: bad value \"eighty\""), std::string::npos) << type;
  EXPECT_THROW(LoadServerConfig("/nonexistent/rooms.json"), std::runtime_error);
}

}  // namespace
}  // namespace skylane::server

namespace skylane::server {
namespace {

TEST(ServerConfig, ReadsTheHostileClientLimits) {
  const auto cfg = ParseServerConfig(R"({"limits": {"idle_timeout_ms": 300, "frame_timeout_ms": 200,
      "min_frame_bytes_per_s": 4096, "max_buffered_bytes": 65536, "max_rooms_per_client": 1,
      "room_idle_close_ms": 500, "evict_after_timeouts": 3, "max_policy_bytes": 1024,
      "drone_max_queued_bytes": 2048, "max_map_file_bytes": 100000}})",
                                     "limits.json");
  EXPECT_EQ(cfg.idle_timeout_ms, 300u);
  EXPECT_EQ(cfg.frame_timeout_ms, 200u);
  EXPECT_EQ(cfg.min_frame_bytes_per_s, 4096u);
  EXPECT_EQ(cfg.max_buffered_bytes, 65536u);
  EXPECT_EQ(cfg.max_rooms_per_client, 1u);
  EXPECT_EQ(cfg.room_idle_close_ms, 500u);
  EXPECT_EQ(cfg.evict_after_timeouts, 3u);
  EXPECT_EQ(cfg.max_policy_bytes, 1024u);
  EXPECT_EQ(cfg.drone_max_queued_bytes, 2048u);
  EXPECT_EQ(cfg.max_map_file_bytes, 100000u);
  try {
    ParseServerConfig(R"({"limits": {"min_frame_bytes_per_s": 0}})", "limits.json");
    FAIL() << "a zero rate was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("limits.min_frame_bytes_per_s"), std::string::npos);
  }
}

TEST(ServerConfig, ReadsTheViewerEndpointAndRecordings) {
  const auto cfg = ParseServerConfig(R"({"http": {"port": 0, "host": "127.0.0.1",
      "replay_dir": "/tmp/r", "max_connections": 4, "max_request_bytes": 1024,
      "idle_timeout_ms": 500, "viewer_max_queued_bytes": 4096, "max_replay_bytes": 8192,
      "max_history_bytes": 2048},
      "rooms": [{"name": "a", "record": "/tmp/a.jsonl"}, {"name": "b"}]})",
                                     "http.json");
  EXPECT_EQ(cfg.http.port, 0);
  EXPECT_EQ(cfg.http.replay_dir, "/tmp/r");
  EXPECT_EQ(cfg.http.max_connections, 4u);
  EXPECT_EQ(cfg.http.max_request_bytes, 1024u);
  EXPECT_EQ(cfg.http.idle_timeout_ms, 500u);
  EXPECT_EQ(cfg.http.viewer_max_queued_bytes, 4096u);
  EXPECT_EQ(cfg.http.max_replay_bytes, 8192u);
  EXPECT_EQ(cfg.http.max_history_bytes, 2048u);
  EXPECT_EQ(cfg.record.size(), 1u);
  EXPECT_EQ(cfg.record.at("a"), "/tmp/a.jsonl");
  EXPECT_EQ(ParseServerConfig("{}", "x.json").http.port, -1);  // off unless asked for
  for (const char* bad : {R"({"http": {"port": 70000}})", R"({"http": {"nope": 1}})",
                          R"({"rooms": [{"name": "a", "record": ""}]})"}) {
    EXPECT_THROW(ParseServerConfig(bad, "bad.json"), std::runtime_error) << bad;
  }
}

}  // namespace
}  // namespace skylane::server

namespace skylane::server {
namespace {

TEST(ServerConfig, ReadsLifelongRooms) {
  const auto cfg = ParseServerConfig(
      R"({"rooms": [{"name": "l", "mode": "lifelong", "num_drones": 4, "max_steps": 5000,
          "order_rate": 120.5, "depots": [0, 3], "order_deadline": 400}]})",
      "lifelong.json");
  ASSERT_EQ(cfg.rooms.size(), 1u);
  const RoomSpec& r = cfg.rooms[0];
  EXPECT_TRUE(r.lifelong);
  EXPECT_DOUBLE_EQ(r.order_rate, 120.5);
  EXPECT_EQ(r.depots, (std::vector<NodeId>{0, 3}));
  EXPECT_EQ(r.order_deadline, 400);
  EXPECT_FALSE(RoomWorldConfig(r).vanish_at_goal);  // lifelong drones stay in the world
  const LifelongConfig lc = RoomLifelongConfig(r, 7);
  EXPECT_EQ(lc.stream.depots, r.depots);
  EXPECT_NE(lc.stream.seed, RoomLifelongConfig(r, 8).stream.seed);  // a stream per episode
  // The wire carries it both ways.
  const RoomSpec back = wire::FromWire(wire::ToWire(r));
  EXPECT_TRUE(back.lifelong);
  EXPECT_DOUBLE_EQ(back.order_rate, 120.5);
  EXPECT_EQ(back.depots, r.depots);
  EXPECT_EQ(back.order_deadline, 400);
  EXPECT_FALSE(wire::FromWire(wire::ToWire(RoomSpec{})).lifelong);
  for (const auto& [text, entry] :
       {std::pair<std::string, std::string>{R"({"rooms": [{"name": "a", "mode": "forever"}]})",
                                            "rooms[0].mode"},
        {R"({"rooms": [{"name": "a", "order_rate": 5}]})", "rooms[0].order_rate"},
        {R"({"rooms": [{"name": "a", "mode": "lifelong", "order_rate": 0}]})",
         "rooms[0].order_rate"},
        {R"({"rooms": [{"name": "a", "mode": "lifelong", "order_deadline": -2}]})",
         "rooms[0].order_deadline"},
        {R"({"rooms": [{"name": "a", "mode": "lifelong", "depots": [1.5]}]})",
         "rooms[0] (a).depots[0]"}}) {
    try {
      ParseServerConfig(text, "c.json");
      ADD_FAILURE() << text << " accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(entry), std::string::npos) << e.what();
    }
  }
}

TEST(ServerConfig, ReadsDrpRooms) {
  const auto cfg = ParseServerConfig(
      R"({"rooms": [{"name": "d", "rules": "drp", "map": "map_3x3", "num_drones": 3,
          "drp_collision": "bounceback", "starts": [0, 2, 6], "goals": [8, 6, 0]}]})",
      "drp.json");
  ASSERT_EQ(cfg.rooms.size(), 1u);
  const RoomSpec& r = cfg.rooms[0];
  EXPECT_EQ(r.rules, RuleSetKind::kDrp);
  EXPECT_EQ(r.drp_collision, DrpCollision::kBounceback);
  EXPECT_EQ(r.starts, (std::vector<NodeId>{0, 2, 6}));
  EXPECT_EQ(r.goals, (std::vector<NodeId>{8, 6, 0}));
  const WorldConfig w = RoomWorldConfig(r);
  EXPECT_EQ(w.rules, RuleSetKind::kDrp);
  EXPECT_EQ(RoomDrpConfig(r).collision, DrpCollision::kBounceback);
  EXPECT_EQ(
      ParseServerConfig(R"({"rooms": [{"name": "s", "num_drones": 2}]})", "s.json").rooms[0].rules,
      RuleSetKind::kSkylane);
  for (const auto& [text, entry] :
       {std::pair<std::string, std::string>{
            R"({"rooms": [{"name": "d", "num_drones": 2, "rules": "chess"}]})", "rooms[0].rules"},
        {R"({"rooms": [{"name": "d", "num_drones": 2, "drp_collision": "bounce"}]})",
         "rooms[0].drp_collision"}}) {
    try {
      ParseServerConfig(text, "bad.json");
      FAIL() << "accepted " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json: " + entry), std::string::npos) << e.what();
    }
  }
}

TEST(ServerConfig, AFifoOrDeviceIsRefusedWithoutReading) {
  testing_support::ExpectDevicesAndFifosRefused(
      "config-fifo.json", "config file", [](const std::string& path) { LoadServerConfig(path); });
}

// "starts": [0.5, 1] was truncated to node 0; 1e300 was an unchecked double -> int cast.
TEST(ServerConfig, FixedTasksAreIntegerNodeIdsInRange) {
  auto room = [](const std::string& starts, const std::string& goals) {
    return R"({"rooms": [{"name": "a", "rules": "drp", "map": "map_3x3", "num_drones": 2,
               "starts": )" +
           starts + R"(, "goals": )" + goals + "}]}";
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {room("[0.5, 1]", "[2, 3]"), "rooms[0] (a).starts[0]: expected an integer node id, got 0.5"},
      {room("[0, 1e300]", "[2, 3]"),
       "rooms[0] (a).starts[1]: expected an integer node id, got 1e+300"},
      {room("[0, 1]", "[2, -1]"), "rooms[0] (a).goals[1]: node id -1 outside 0..999999"},
      {room("[0, 1]", "[2, 4294967298]"), "rooms[0] (a).goals[1]: node id 4294967298 outside"},
      {room("[0, 1]", "[2, 18446744073709551615]"), "rooms[0] (a).goals[1]: node id"},
      {room("[0, \"1\"]", "[2, 3]"), "rooms[0] (a).starts[1]: expected an integer node id"},
      {room("7", "[2, 3]"), "rooms[0] (a).starts: expected an array of node ids, got 7"},
  };
  for (const auto& [text, expect] : cases) {
    const std::string error = ErrorOf(text);
    EXPECT_NE(error.find("rooms.json: " + expect), std::string::npos) << text << "\n" << error;
  }
  const auto ok = ParseServerConfig(room("[0, 1]", "[999999, 3]"), "ok.json");
  EXPECT_EQ(ok.rooms[0].goals, (std::vector<NodeId>{999999, 3}));
}

}  // namespace
}  // namespace skylane::server

namespace skylane::server {
namespace {

TEST(ServerConfig, ReadsTheDrainAndTheMetricsEndpoint) {
  const ServerConfig defaults;
  EXPECT_EQ(defaults.drain_seconds, 30u);
  EXPECT_EQ(defaults.metrics.port, -1);
  const auto cfg = ParseServerConfig(
      R"({"drain_seconds": 5, "metrics": {"port": 9464, "host": "0.0.0.0"}})", "rooms.json");
  EXPECT_EQ(cfg.drain_seconds, 5u);
  EXPECT_EQ(cfg.metrics.port, 9464);
  EXPECT_EQ(cfg.metrics.host, "0.0.0.0");
  EXPECT_NE(ErrorOf(R"({"metrics": {"port": 70000}})").find("rooms.json: metrics.port"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"metrics": {"path": "/m"}})").find("metrics.path: unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"drain_seconds": -1})").find("<root>.drain_seconds"), std::string::npos);
}

}  // namespace
}  // namespace skylane::server
