// The probes and the Prometheus metrics: /healthz, /readyz and /metrics on the viewer's port and
// alone on the metrics port (which serves nothing else); the exposition is well formed (HELP and
// TYPE for every family, one prefix, escaped labels) and counts what the rooms and clients did.
#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "client/client.h"
#include "http_test_support.h"
#include "loop_server.h"
#include "net_test_support.h"
#include "server/server.h"

namespace skylane {
namespace {

namespace asio = boost::asio;
using httptest::Get;

// A server with the metrics endpoint on its own port too.
class MetricsServer : public servertest::LoopServer {
 public:
  explicit MetricsServer(server::ServerConfig config) : LoopServer(WithMetricsPort(config)) {}
  uint16_t metrics_port() { return server().metrics_port(); }

 private:
  static server::ServerConfig WithMetricsPort(server::ServerConfig c) {
    c.metrics.port = 0;
    return c;
  }
};

// Samples of an exposition by series ("name{labels}"), after checking its syntax: every sample's
// family has HELP and TYPE lines before it, every name has the skylane_ prefix.
std::map<std::string, double> Parse(const std::string& text) {
  std::map<std::string, double> samples;
  std::set<std::string> helped, typed;
  std::map<std::string, std::string> types;
  const std::regex help(R"(# HELP (skylane_[a-z_]+) \S.*)");
  const std::regex type(R"(# TYPE (skylane_[a-z_]+) (counter|gauge|histogram))");
  const std::regex sample(
      R"((skylane_[a-z_]+)(\{[a-z]+="(?:[^"\\\n]|\\[\\"n])*"(?:,[a-z]+="(?:[^"\\\n]|\\[\\"n])*")*\})? (\S+))");
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_match(line, m, help)) {
      helped.insert(m[1]);
    } else if (std::regex_match(line, m, type)) {
      typed.insert(m[1]);
      types[m[1]] = m[2];
    } else if (std::regex_match(line, m, sample)) {
      std::string family = m[1];
      for (const char* suffix : {"_bucket", "_sum", "_count"}) {
        const std::string s(suffix);
        const std::string base =
            family.size() > s.size() ? family.substr(0, family.size() - s.size()) : "";
        if (family.size() > s.size() &&
            family.compare(family.size() - s.size(), s.size(), s) == 0 && types.count(base) &&
            types[base] == "histogram") {
          family = base;
        }
      }
      EXPECT_TRUE(helped.count(family)) << "no HELP before " << line;
      EXPECT_TRUE(typed.count(family)) << "no TYPE before " << line;
      if (types[family] == "counter") {
        EXPECT_EQ(family.substr(family.size() - 6), "_total") << line;
      }
      samples[std::string(m[1]) + std::string(m[2])] = std::stod(m[3]);
    } else {
      ADD_FAILURE() << "not a line of the text format: '" << line << "'";
    }
  }
  return samples;
}

TEST(ServerMetrics, ProbesAnswerOnBothPortsAndTheMetricsPortServesNothingElse) {
  MetricsServer s(nettest::Config({nettest::Room("a", 1)}));
  for (uint16_t port : {s.http_port(), s.metrics_port()}) {
    EXPECT_EQ(Get(port, "/healthz"), std::make_pair(200, std::string("ok\n")));
    const auto ready = Get(port, "/readyz");
    EXPECT_EQ(ready.first, 200);
    EXPECT_NE(ready.second.find("draining: no"), std::string::npos) << ready.second;
    EXPECT_EQ(Get(port, "/metrics").first, 200);
  }
  EXPECT_EQ(Get(s.http_port(), "/rooms").first, 200);
  for (const char* other : {"/", "/rooms", "/viewer.js", "/replays", "/ws?room=a"}) {
    EXPECT_EQ(Get(s.metrics_port(), other).first, 404) << other;
  }
}

TEST(ServerMetrics, CountStepsEpisodesFramesAndErrorsInAWellFormedExposition) {
  auto weird = nettest::Room("q\"u\\o\nte", 1);  // a room name the label must escape
  MetricsServer s(nettest::Config({nettest::Room("a", 2), weird}));
  const auto before = Parse(Get(s.metrics_port(), "/metrics").second);
  int build_info = 0;
  for (const auto& [series, value] : before) {
    if (series.rfind("skylane_build_info{version=\"", 0) == 0 && value == 1) ++build_info;
  }
  EXPECT_EQ(build_info, 1);
  EXPECT_EQ(before.at("skylane_room_steps_total{room=\"a\"}"), 0);
  EXPECT_EQ(before.at("skylane_room_steps_total{room=\"q\\\"u\\\\o\\nte\"}"), 0);
  EXPECT_EQ(before.at("skylane_rooms"), 2);
  EXPECT_EQ(before.at("skylane_ready"), 1);

  // A client flies 3 episodes of room a and counts the steps it saw; then sends a stale action.
  int steps = 0;
  {
    client::Client c(nettest::Options("counter"));
    c.Connect("127.0.0.1", s.port());
    const auto room = c.Join("a");
    c.Claim(2);
    c.on_step_result = [&](const wire::StepResult&) { ++steps; };
    ASSERT_EQ(nettest::Fly(c, room, 3), 3);
    wire::Envelope stale;
    stale.mutable_action()->set_episode(999);
    stale.mutable_action()->set_drone(0);
    c.Send(stale);
    ASSERT_TRUE(nettest::AwaitError(c).has_value());
    c.Goodbye();
  }
  ASSERT_GT(steps, 0);
  // The client's goodbye ends its session asynchronously: poll until the server has seen it.
  std::map<std::string, double> after;
  for (int i = 0; i < 100; ++i) {
    after = Parse(Get(s.metrics_port(), "/metrics").second);
    if (after.at("skylane_sessions") == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(after.at("skylane_sessions"), 0);
  // The room kept stepping its running 4th episode a little after the third ended: at least.
  EXPECT_GE(after.at("skylane_room_steps_total{room=\"a\"}"), steps);
  EXPECT_GE(after.at("skylane_room_episodes_total{room=\"a\"}"), 3);
  EXPECT_EQ(after.at("skylane_step_duration_seconds_count"),
            after.at("skylane_room_steps_total{room=\"a\"}"));
  EXPECT_EQ(after.at("skylane_step_duration_seconds_bucket{le=\"+Inf\"}"),
            after.at("skylane_step_duration_seconds_count"));
  EXPECT_GT(after.at("skylane_step_duration_seconds_sum"), 0);
  EXPECT_GE(after.at("skylane_errors_total{code=\"STALE_ACTION\"}"), 1);
  EXPECT_EQ(after.at("skylane_errors_total{code=\"SLOW_CONSUMER\"}"), 0);
  EXPECT_EQ(after.at("skylane_connections_accepted_total"), 1);
  // Every step is one frame per drone in (actions) and several out (observations, results).
  EXPECT_GE(after.at("skylane_frames_received_total"), steps);
  EXPECT_GE(after.at("skylane_frames_sent_total"), steps);
  EXPECT_GT(after.at("skylane_received_bytes_total"), after.at("skylane_frames_received_total"));
  EXPECT_GT(after.at("skylane_sent_bytes_total"), after.at("skylane_frames_sent_total"));
  EXPECT_EQ(after.at("skylane_map_load_failures_total"), 0);
}

TEST(ServerMetrics, CountsMapLoadFailuresAndTheExpositionStaysSmall) {
  MetricsServer s(nettest::Config({nettest::Room("a", 1)}));
  client::Client c(nettest::Options("creator"));
  c.Connect("127.0.0.1", s.port());
  wire::RoomConfig bad;
  bad.set_name("bad");
  bad.set_map("no-such-map");
  bad.set_num_drones(1);
  EXPECT_THROW(c.Create(bad), client::ClientError);
  const auto text = Get(s.metrics_port(), "/metrics").second;
  const auto m = Parse(text);
  EXPECT_EQ(m.at("skylane_map_load_failures_total"), 1);
  EXPECT_EQ(m.at("skylane_errors_total{code=\"BAD_ROOM_CONFIG\"}"), 1);
  // One room: a few kilobytes (each further room adds two lines).
  EXPECT_LT(text.size(), 16u << 10);
}

}  // namespace
}  // namespace skylane
