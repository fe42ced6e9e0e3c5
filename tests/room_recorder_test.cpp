// A room with "record" in the server config writes its episodes as a replay file that replays
// identically through the World.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "client/client.h"
#include "common/replay/replay_check.h"
#include "common/replay/replay_reader.h"
#include "net_test_support.h"
#include "server/server.h"
#include "server/server_config.h"

namespace skylane {
namespace {

TEST(RoomRecorder, RecordsEveryEpisodeOfARoomConsistently) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("skylane-room-record-" + std::to_string(::getpid()) + ".jsonl");
  auto config = server::ParseServerConfig(
      R"({"rooms": [{"name": "rec", "map": "aoba18", "num_drones": 3, "seed": 5,
                     "record": ")" +
          path.string() + R"("}]})",
      "test.json");
  ASSERT_EQ(config.record.at("rec"), path.string());
  config.handshake_timeout_ms = 3000;
  {
    nettest::TestServer server(config);
    EXPECT_EQ(nettest::GoodClientFlies(server.port(), "rec", 3, 4), 4);
  }  // the server shuts down: the recording is closed
  const Replay replay = ReadReplay(path.string());
  EXPECT_EQ(replay.header.map, "aoba18");
  EXPECT_EQ(replay.header.seed, 5u);
  ASSERT_GE(replay.episodes.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(replay.episodes[k].episode, k);
    EXPECT_GT(replay.episodes[k].steps.size(), 0u);
  }
  const ReplayCheck check = CheckReplay(replay);
  EXPECT_TRUE(check.ok()) << check.first_diff;
  EXPECT_EQ(check.identical, check.episodes);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace skylane
