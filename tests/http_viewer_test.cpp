// The viewer's HTTP endpoint: the page and nothing else, GET /rooms, replay files from one folder,
// and the WebSocket stream of a room's steps; a viewer that never reads is dropped while the room
// keeps stepping.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <atomic>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "client/client.h"
#include "common/maps/map_file.h"
#include "common/replay/replay_check.h"
#include "common/replay/replay_lines.h"
#include "common/replay/replay_reader.h"
#include "http_test_support.h"
#include "loop_server.h"
#include "net_test_support.h"
#include "server/http_server.h"
#include "server/server.h"

namespace skylane {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using httptest::Get;
using httptest::ReceiveTimeout;
using nlohmann::json;

using HttpTestServer = servertest::LoopServer;

// A WebSocket viewer of `room`; `receive_buffer` > 0 shrinks its socket's receive buffer.
struct WsViewer {
  asio::io_context io;
  websocket::stream<tcp::socket> ws{io};
  WsViewer(uint16_t port, const std::string& room, int receive_buffer = 0) {
    auto& s = ws.next_layer();
    s.open(tcp::v4());
    if (receive_buffer > 0) s.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    s.connect({asio::ip::make_address("127.0.0.1"), port});
    ReceiveTimeout(s, 10);
    ws.handshake("127.0.0.1", "/ws?room=" + room);
  }
  void Send(const std::string& text) { ws.write(asio::buffer(text)); }
  // The next message as JSON; null when the stream ends.
  json Next() {
    beast::flat_buffer buf;
    beast::error_code ec;
    ws.read(buf, ec);
    if (ec) return nullptr;
    return json::parse(beast::buffers_to_string(buf.data()));
  }
};

server::RoomSpec Spec(const std::string& name, const std::string& map, int drones) {
  server::RoomSpec spec;
  spec.name = name;
  spec.map = map;
  spec.num_drones = drones;
  spec.seed = 3;
  spec.step_timeout_ms = 3000;
  return spec;
}

TEST(HttpViewer, ServesThePageAndNothingElse) {
  HttpTestServer server(nettest::Config({Spec("r", "near-grid9", 2)}));
  const auto page = Get(server.http_port(), "/");
  EXPECT_EQ(page.first, 200);
  EXPECT_NE(page.second.find("<canvas id=\"map\""), std::string::npos);
  EXPECT_EQ(Get(server.http_port(), "/index.html").second, page.second);
  EXPECT_EQ(Get(server.http_port(), "/viewer.js").first, 200);
  for (const char* bad :
       {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "/viewer.js/../index.html",
        "/tools/viewer/index.html", "//etc/passwd", "/index.html%00", "/..%2fCMakeLists.txt"}) {
    const auto r = Get(server.http_port(), bad);
    EXPECT_EQ(r.first, 404) << bad;
    EXPECT_EQ(r.second.find("cmake"), std::string::npos) << bad;
  }
}

TEST(HttpViewer, ListsRooms) {
  HttpTestServer server(nettest::Config({Spec("a", "near-grid9", 2), Spec("b", "aoba18", 3)}));
  const auto r = Get(server.http_port(), "/rooms");
  ASSERT_EQ(r.first, 200);
  const json j = json::parse(r.second);
  ASSERT_EQ(j["rooms"].size(), 2u);
  EXPECT_EQ(j["rooms"][1]["name"], "b");
  EXPECT_EQ(j["rooms"][1]["map"], "aoba18");
  EXPECT_EQ(j["rooms"][1]["drones"], 3);
  EXPECT_EQ(j["rooms"][0]["step"], 0);
  EXPECT_EQ(j["rooms"][0]["running"], false);
}

TEST(HttpViewer, ServesReplaysOnlyFromItsFolderByPlainName) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skylane-http-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Map map = LoadMap(ResolveMapPath("near-grid9"));
  ReplayHeader header;
  header.map = "near-grid9";
  header.graph = map.graph;
  std::ofstream(dir / "one.jsonl") << ReplayHeaderLine(header) << "\n";
  std::ofstream(dir / "notes.txt") << "not a replay\n";
  std::ofstream(dir / "big.jsonl") << ReplayHeaderLine(header) << "\n" << std::string(5000, ' ');
  auto config = nettest::Config({Spec("r", "near-grid9", 2)});
  config.http.replay_dir = dir.string();
  config.http.max_replay_bytes = 4000;
  HttpTestServer server(config);
  const auto list = Get(server.http_port(), "/replays");
  EXPECT_EQ(json::parse(list.second)["replays"],
            json::array({"big.jsonl", "notes.txt", "one.jsonl"}));
  const auto one = Get(server.http_port(), "/replay?path=one.jsonl");
  EXPECT_EQ(one.first, 200);
  EXPECT_EQ(json::parse(one.second.substr(0, one.second.find('\n')))["format"],
            "skylane.replay.v1");
  EXPECT_EQ(Get(server.http_port(), "/replay?path=notes.txt").first, 415);
  EXPECT_EQ(Get(server.http_port(), "/replay?path=big.jsonl").first, 413);
  for (const char* bad :
       {"../CMakeLists.txt", "%2e%2e%2fCMakeLists.txt", "/etc/passwd", ".", "..", ""}) {
    const auto r = Get(server.http_port(), std::string("/replay?path=") + bad);
    EXPECT_EQ(r.first, 400) << bad;
    EXPECT_EQ(r.second.find(dir.string()), std::string::npos) << bad;
  }
  const auto missing = Get(server.http_port(), "/replay?path=nope.jsonl");
  EXPECT_EQ(missing.first, 404);
  EXPECT_EQ(missing.second.find(dir.string()), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(HttpViewer, WebSocketViewerReceivesEveryStepOfARunningRoom) {
  HttpTestServer server(nettest::Config({Spec("r", "near-grid9", 2)}));
  WsViewer viewer(server.http_port(), "r");
  const json header = viewer.Next();
  EXPECT_EQ(header["format"], "skylane.replay.v1");
  EXPECT_EQ(header["room"], "r");
  EXPECT_EQ(header["live"], true);
  EXPECT_EQ(header["nodes"].size(), 9u);
  std::thread fly([&] { EXPECT_EQ(nettest::GoodClientFlies(server.port(), "r", 2, 3), 3); });
  int episodes = 0, steps = 0, expected_t = 0;
  while (episodes < 3) {
    const json m = viewer.Next();
    ASSERT_FALSE(m.is_null()) << "stream ended after " << episodes << " episodes";
    if (m.contains("episode")) {
      EXPECT_EQ(m["episode"], episodes);
      EXPECT_EQ(m["starts"].size(), 2u);
      expected_t = 1;
    } else if (m.contains("t")) {
      EXPECT_EQ(m["t"], expected_t++);  // every step, in order
      EXPECT_EQ(m["drones"].size(), 2u);
      EXPECT_EQ(m["actions"].size(), 2u);
      ++steps;
    } else if (m.contains("end")) {
      EXPECT_GT(m["team_cost"].get<int>(), 0);
      ++episodes;
    }
  }
  fly.join();
  EXPECT_GT(steps, 3);
  // A viewer of a room that does not exist is told so.
  WsViewer nobody(server.http_port(), "nope");
  EXPECT_NE(nobody.Next().value("error", "").find("no open room"), std::string::npos);
}

TEST(HttpViewer, ViewerThatNeverReadsIsDroppedWhileTheRoomKeepsStepping) {
  auto config = nettest::Config({Spec("big", "aoba43", 10)});
  config.http.viewer_max_queued_bytes = 16 << 10;
  // No ping deadline: the stalled viewer never answers pings, and on a slow (sanitized, loaded)
  // run the 30 s default closed it before its queue filled, which is not the drop under test.
  config.http.idle_timeout_ms = 0;
  auto server = std::make_unique<HttpTestServer>(config);
  WsViewer reader(server->http_port(), "big");
  WsViewer stalled(server->http_port(), "big", /*receive_buffer=*/4096);
  ASSERT_FALSE(stalled.Next().is_null());  // the header; then it never reads again
  std::map<uint64_t, int> seen;            // episode -> its last step, as the reader saw them
  bool in_order = true;
  std::thread read([&] {
    int64_t episode = -1;
    int expected_t = 0;
    while (true) {
      const json m = reader.Next();
      if (m.is_null() || m.contains("closed")) break;
      if (m.contains("episode")) {
        episode = m["episode"].get<int64_t>();
        expected_t = 1;
      }
      if (m.contains("t")) {
        in_order = in_order && m["t"] == expected_t++;
        seen[episode] = m["t"].get<int>();
      }
    }
  });
  client::Client c(nettest::Options("drones"));
  c.Connect("127.0.0.1", server->port());
  const auto handle = c.Join("big");
  c.Claim(10);
  std::map<uint64_t, int> flown_steps;  // episode -> its last step, as the drones flew them
  c.on_step_result = [&](const wire::StepResult& r) { flown_steps[r.episode()] = r.step(); };
  int flown = 0, episodes_after_drop = 0;
  constexpr int kMaxEpisodes = 3000;  // bounded: the drop comes long before (tens of episodes)
  while (flown < kMaxEpisodes && episodes_after_drop < 5) {
    flown += nettest::Fly(c, handle, 1);
    if (server->http().viewers_dropped() > 0) ++episodes_after_drop;
  }
  EXPECT_EQ(server->http().viewers_dropped(), 1u)
      << "the stalled viewer was not dropped in " << flown << " episodes";
  EXPECT_EQ(episodes_after_drop, 5);  // the room went on stepping after the drop
  std::cout << "stalled viewer dropped; " << flown << " episodes flown\n";
  server.reset();  // the room closes: the reader's stream ends
  read.join();
  // The reading viewer saw every step of every episode the drones flew, in order.
  EXPECT_TRUE(in_order);
  for (int e = 0; e < flown; ++e) EXPECT_EQ(seen[e], flown_steps[e]) << "episode " << e;
}

TEST(HttpViewer, ViewerAsksToRecordTheNextEpisodes) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skylane-http-rec-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto config = nettest::Config({Spec("r", "aoba18", 3)});
  config.http.replay_dir = dir.string();
  auto server = std::make_unique<HttpTestServer>(config);
  WsViewer viewer(server->http_port(), "r");
  ASSERT_EQ(viewer.Next()["format"], "skylane.replay.v1");
  viewer.Send(R"({"record": 0})");
  EXPECT_TRUE(viewer.Next().contains("record_error"));
  viewer.Send(R"({"record": 2})");
  const json answer = viewer.Next();
  ASSERT_TRUE(answer.contains("recording")) << answer.dump();
  const std::string name = answer["recording"];
  EXPECT_EQ(name, "room-r-1.jsonl");
  EXPECT_EQ(nettest::GoodClientFlies(server->port(), "r", 3, 3), 3);
  server.reset();
  const Replay replay = ReadReplay((dir / name).string());
  ASSERT_EQ(replay.episodes.size(), 2u);  // the next two episodes, then the file is closed
  EXPECT_EQ(replay.episodes[0].episode, 0);
  const ReplayCheck check = CheckReplay(replay);
  EXPECT_TRUE(check.ok()) << check.first_diff;
  std::filesystem::remove_all(dir);
}

// A DRP room streams and records like any other: its header says rules "drp" with the DRP
// collision mode and speed (its steps carry every drone's DRP point, tests/replay_test.cpp).
TEST(HttpViewer, DrpRoomIsStreamedAndRecorded) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skylane-http-drp-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  server::RoomSpec drp = Spec("d", "map_3x3", 2);
  drp.rules = RuleSetKind::kDrp;
  drp.drp_collision = DrpCollision::kBounceback;
  auto config = nettest::Config({drp});
  config.http.replay_dir = dir.string();
  auto server = std::make_unique<HttpTestServer>(config);
  WsViewer viewer(server->http_port(), "d");
  const json header = viewer.Next();
  EXPECT_EQ(header["format"], "skylane.replay.v1");
  EXPECT_EQ(header["rules"], "drp");
  EXPECT_EQ(header["drp_collision"], "bounceback");
  EXPECT_GT(header["drp_speed"].get<double>(), 0.0);
  EXPECT_EQ(header["nodes"].size(), 9u);
  viewer.Send(R"({"record": 2})");
  const json answer = viewer.Next();
  ASSERT_TRUE(answer.contains("recording")) << answer.dump();
  const auto [status, body] = Get(server->http_port(), "/rooms");
  EXPECT_EQ(status, 200);
  EXPECT_EQ(json::parse(body)["rooms"][0]["rules"], "drp");
  server.reset();
  const Replay replay = ReadReplay((dir / answer["recording"].get<std::string>()).string());
  EXPECT_EQ(replay.header.world.rules, RuleSetKind::kDrp);
  EXPECT_EQ(replay.header.drp.collision, DrpCollision::kBounceback);
  std::filesystem::remove_all(dir);
}

// A lifelong room streams and records its orders: the episode line carries the episode's orders
// (from the reset world), every step its order events, and the recording checks by re-flying
// each episode from its orders.
TEST(HttpViewer, LifelongRoomIsStreamedAndRecordedWithItsOrders) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("skylane-http-lifelong-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  server::RoomSpec spec = Spec("l", "aoba18", 3);
  spec.lifelong = true;
  spec.order_rate = 150;
  spec.max_steps = 120;  // the horizon
  auto config = nettest::Config({spec});
  config.http.replay_dir = dir.string();
  auto server = std::make_unique<HttpTestServer>(config);
  WsViewer viewer(server->http_port(), "l");
  const json header = viewer.Next();
  EXPECT_EQ(header["mode"], "lifelong");
  viewer.Send(R"({"record": 2})");
  const json answer = viewer.Next();
  ASSERT_TRUE(answer.contains("recording")) << answer.dump();
  std::thread fly([&] { EXPECT_EQ(nettest::GoodClientFlies(server->port(), "l", 3, 2), 2); });
  int episodes = 0, steps_with_orders = 0;
  size_t orders = 0;
  while (episodes < 2) {
    const json m = viewer.Next();
    ASSERT_FALSE(m.is_null()) << "stream ended after " << episodes << " episodes";
    if (m.contains("episode")) {
      ASSERT_TRUE(m.contains("orders") && m.contains("start_orders")) << m.dump();
      orders += m["orders"].size();
    } else if (m.contains("t")) {
      ASSERT_TRUE(m.contains("orders")) << m.dump();
      if (!m["orders"].empty()) ++steps_with_orders;
    } else if (m.contains("end")) {
      ++episodes;
    }
  }
  fly.join();
  EXPECT_GT(orders, 0u);
  EXPECT_GT(steps_with_orders, 0);
  server.reset();
  const Replay replay = ReadReplay((dir / answer["recording"].get<std::string>()).string());
  ASSERT_EQ(replay.episodes.size(), 2u);
  EXPECT_TRUE(replay.header.lifelong);
  EXPECT_FALSE(replay.episodes[0].orders.empty());
  const ReplayCheck check = CheckReplay(replay);
  EXPECT_TRUE(check.ok()) << check.first_diff;
  std::filesystem::remove_all(dir);
}

// The resident memory of this process (kB), from /proc/self/status.
long ResidentKb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// Replay downloads are streamed from the file a chunk at a time, not copied whole per fetcher on
// the event loop: fetchers that do not read hold no copy of the file, at most max_replay_streams
// of them stream at once (then 503), the rooms keep stepping, and a hostile first line is
// refused without being parsed whole.
TEST(HttpViewer, ReplayDownloadsAreStreamedUnderAGlobalBudget) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skylane-http-big-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Map map = LoadMap(ResolveMapPath("near-grid9"));
  ReplayHeader header;
  header.map = "near-grid9";
  header.graph = map.graph;
  std::string content = ReplayHeaderLine(header) + "\n";
  while (content.size() < (24u << 20)) content += std::string(1023, 'x') + "\n";
  std::ofstream(dir / "big.jsonl", std::ios::binary) << content;
  std::ofstream(dir / "deep.jsonl", std::ios::binary) << std::string(8u << 20, '[') << "\n";
  auto config = nettest::Config({Spec("r", "near-grid9", 2)});
  config.http.replay_dir = dir.string();
  config.http.max_replay_streams = 3;
  HttpTestServer server(config);
  EXPECT_EQ(Get(server.http_port(), "/replay?path=deep.jsonl").first, 415);
  const long before = ResidentKb();
  std::vector<std::unique_ptr<tcp::socket>> stalled;
  asio::io_context io;
  for (int i = 0; i < 3; ++i) {  // each asks for the file and never reads
    auto s = std::make_unique<tcp::socket>(io);
    s->open(tcp::v4());
    s->set_option(asio::socket_base::receive_buffer_size(4096));
    s->connect({asio::ip::make_address("127.0.0.1"), server.http_port()});
    const std::string get = "GET /replay?path=big.jsonl HTTP/1.1\r\nHost: x\r\n\r\n";
    asio::write(*s, asio::buffer(get));
    stalled.push_back(std::move(s));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // A fourth waits for a slot; the rooms step on meanwhile.
  EXPECT_EQ(Get(server.http_port(), "/replay?path=big.jsonl").first, 503);
  EXPECT_EQ(nettest::GoodClientFlies(server.port(), "r", 2, 2), 2);
  const long held = ResidentKb() - before;
  // Three whole copies would be 72 MiB or more (the old code held two per fetcher); the bound
  // leaves room for what ASan's allocator holds of its own (8.1 MiB seen on a loaded run).
  EXPECT_LT(held, 36 * 1024) << "kB held by three stalled downloads of a 24 MiB replay";
  stalled.clear();  // the slots free up once the server sees them gone
  std::pair<int, std::string> got{0, ""};
  for (int i = 0; i < 100 && got.first != 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    got = Get(server.http_port(), "/replay?path=big.jsonl");
  }
  EXPECT_EQ(got.first, 200);
  EXPECT_TRUE(got.second == content) << got.second.size() << " bytes of " << content.size();
  std::filesystem::remove_all(dir);
}

// The next answer to a viewer's message ({"recording": ...} or {"record_error": ...}), skipping
// the room's stream; null when the stream ends.
json NextAnswer(WsViewer& viewer) {
  for (;;) {
    json m = viewer.Next();
    if (m.is_null() || m.contains("recording") || m.contains("record_error")) return m;
  }
}

// Recordings viewers start are counted and share a byte budget: past either, a request is
// refused, and a recording that runs out of bytes ends its episode (aborted) and closes, so its
// file stays a valid replay.
TEST(HttpViewer, ViewerRecordingsHaveACountAndAByteBudget) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("skylane-http-budget-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto config = nettest::Config({Spec("r", "near-grid9", 2)});
  config.http.replay_dir = dir.string();
  config.http.max_viewer_recordings = 2;
  config.http.max_viewer_recording_bytes = 6000;  // the header and a few dozen steps
  auto server = std::make_unique<HttpTestServer>(config);
  WsViewer viewer(server->http_port(), "r");
  ASSERT_EQ(viewer.Next()["format"], "skylane.replay.v1");
  viewer.Send(R"({"record": 50})");
  const json first = NextAnswer(viewer);
  ASSERT_TRUE(first.contains("recording")) << first.dump();
  EXPECT_EQ(nettest::GoodClientFlies(server->port(), "r", 2, 12), 12);
  // The budget ran out before 50 episodes: the next request is refused for it.
  viewer.Send(R"({"record": 1})");
  const json second = NextAnswer(viewer);
  ASSERT_TRUE(second.contains("record_error")) << second.dump();
  EXPECT_NE(second["record_error"].get<std::string>().find("budget"), std::string::npos);
  server.reset();
  const auto path = dir / first["recording"].get<std::string>();
  EXPECT_LE(std::filesystem::file_size(path), 6000u + 1024u);  // at most one line past it
  const Replay replay = ReadReplay(path.string());
  ASSERT_GE(replay.episodes.size(), 1u);
  EXPECT_LT(replay.episodes.size(), 50u);
  std::filesystem::remove_all(dir);

  // The count: two recordings per run here, the third is refused.
  std::filesystem::create_directories(dir);
  config.http.max_viewer_recording_bytes = 64u << 20;
  server = std::make_unique<HttpTestServer>(config);
  WsViewer counted(server->http_port(), "r");
  ASSERT_EQ(counted.Next()["format"], "skylane.replay.v1");
  for (int k = 0; k < 2; ++k) {
    counted.Send(R"({"record": 1})");
    const json ok = NextAnswer(counted);
    ASSERT_TRUE(ok.contains("recording")) << ok.dump();
    EXPECT_EQ(nettest::GoodClientFlies(server->port(), "r", 2, 2), 2);
  }
  counted.Send(R"({"record": 1})");
  const json refused = NextAnswer(counted);
  ASSERT_TRUE(refused.contains("record_error")) << refused.dump();
  EXPECT_NE(refused["record_error"].get<std::string>().find("at most 2"), std::string::npos);
  server.reset();
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace skylane
