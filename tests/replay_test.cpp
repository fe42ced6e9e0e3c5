// Replay files: a recorded episode reads back and replays identically through the World; the
// reader refuses malformed and out-of-range input naming the line and field.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/core/rules.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/drp/world_factory.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/paths/shortest_paths.h"
#include "common/replay/replay_check.h"
#include "common/replay/replay_lines.h"
#include "common/replay/replay_reader.h"
#include "common/replay/replay_svg.h"
#include "common/replay/replay_writer.h"
#include "device_inputs.h"

namespace skylane {
namespace {

std::shared_ptr<const Graph> Square() {  // 0-1-2-3-0, edges of 1 and 2 steps
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode({"", double(i % 2), double(i / 2)});
  g->AddEdge(0, 1, 1.0);
  g->AddEdge(1, 3, 2.0);
  g->AddEdge(3, 2, 1.0);
  g->AddEdge(2, 0, 2.0);
  return g;
}

// Flies one episode of the task with these joint actions (until the world is done) and records
// it as episode `episode`, then closes the file.
void FlyAndRecord(ReplayWriter* w, const ReplayHeader& h, int episode, const Task& task,
                  const std::vector<std::vector<NodeId>>& plan) {
  World world = MakeWorld(h.graph, h.world, h.drp);
  w->BeginEpisode(episode, task);
  world.Reset(task);
  for (const auto& a : plan) {
    if (world.done()) break;
    const StepResult r = world.Step(a);
    w->Step(world, a, r);
  }
  w->EndEpisode(world);
  w->Close();
}

std::string Record(const std::string& path) {
  ReplayHeader h;
  h.map = "square";
  h.policy = "fixed";
  h.version = "test";
  h.graph = Square();
  h.world.max_steps = 20;
  h.world.vanish_at_goal = false;
  ReplayWriter w(path, h);
  FlyAndRecord(&w, h, 7, Task{{0, 3}, {3, 0}}, {{1, 2}, {3, 0}, {3, 0}, {3, 0}});
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Replay, RoundTripAndCheck) {
  const std::string path = ::testing::TempDir() + "/square.jsonl";
  Record(path);
  const Replay r = ReadReplay(path);
  ASSERT_EQ(r.episodes.size(), 1u);
  EXPECT_EQ(r.episodes[0].episode, 7);
  EXPECT_EQ(r.header.map_hash, MapHash(*Square()));
  const ReplayCheck c = CheckReplay(r);
  EXPECT_TRUE(c.ok()) << c.first_diff;
  EXPECT_EQ(c.identical, 1);
  const std::string svg = RenderEpisodeSvg(r, 0, {});
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_THROW(RenderEpisodeSvg(r, 1, {}), std::invalid_argument);
}

TEST(Replay, SvgGivesEveryDroneBeyondThePaletteAWholeColour) {
  // 30 drones on a line of 60 nodes: drones past the fixed palette get hsl() colours, and every
  // one of them must be complete (a 16-byte buffer once cut "hsl(137,70%,45%)" to 15 chars).
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 60; ++i) g->AddNode({"", double(i), 0.0});
  for (int i = 0; i + 1 < 60; ++i) g->AddEdge(i, i + 1, 1.0);
  ReplayHeader h;
  h.map = "line60";
  h.policy = "fixed";
  h.version = "test";
  h.graph = g;
  h.world.max_steps = 5;
  const std::string path = ::testing::TempDir() + "/line60.jsonl";
  Task task;
  for (int d = 0; d < 30; ++d) {
    task.starts.push_back(2 * d);
    task.goals.push_back(2 * d + 1);
  }
  {
    ReplayWriter w(path, h);
    World world = MakeWorld(h.graph, h.world, h.drp);
    world.Reset(task);
    w.BeginEpisode(0, task);
    const StepResult r = world.Step(task.goals);
    w.Step(world, task.goals, r);
    w.EndEpisode(world);
    w.Close();
  }
  const std::string svg = RenderEpisodeSvg(ReadReplay(path), 0, {});
  auto whole_colour = [](const std::string& c) {  // hsl(H,70%,45%) with H of 1 to 3 digits
    const std::string tail = ",70%,45%)";
    if (c.size() < 4 + 1 + tail.size() || c.size() > 4 + 3 + tail.size()) return false;
    if (c.compare(0, 4, "hsl(") != 0 || !c.ends_with(tail)) return false;
    const std::string hue = c.substr(4, c.size() - 4 - tail.size());
    return std::all_of(hue.begin(), hue.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
  };
  int opened = 0, whole = 0;
  for (size_t at = svg.find("hsl("); at != std::string::npos; at = svg.find("hsl(", at + 1)) {
    ++opened;
    const size_t quote = svg.find('"', at);  // a colour is an attribute value
    if (whole_colour(svg.substr(at, quote - at))) ++whole;
  }
  EXPECT_GT(opened, 0) << "no drone past the palette was drawn";
  EXPECT_EQ(whole, opened);
}

TEST(Replay, AnAbortedEpisodeChecksOnlyWhenMarkedSo) {
  const std::string path = ::testing::TempDir() + "/square-cut.jsonl";
  ReplayHeader h;
  h.map = "square";
  h.graph = Square();
  h.world.max_steps = 20;
  {
    ReplayWriter w(path, h);
    World world = MakeWorld(h.graph, h.world, h.drp);
    const Task task{{0, 3}, {3, 0}};
    world.Reset(task);
    w.BeginEpisode(0, task);
    const std::vector<NodeId> a = {1, 2};
    const StepResult r = world.Step(a);  // one step, then cut (a room closing)
    w.Step(world, a, r);
    w.EndEpisode(world, /*aborted=*/true);
    w.Close();
  }
  Replay r = ReadReplay(path);
  ASSERT_EQ(r.episodes.size(), 1u);
  EXPECT_TRUE(r.episodes[0].aborted);
  EXPECT_TRUE(CheckReplay(r).ok()) << CheckReplay(r).first_diff;
  r.episodes[0].aborted = false;  // the same end claimed as a finished episode: a difference
  EXPECT_NE(CheckReplay(r).first_diff.find("end:"), std::string::npos);
}

TEST(Replay, CheckFindsADifferentWorld) {
  const std::string path = ::testing::TempDir() + "/square2.jsonl";
  Record(path);
  Replay r = ReadReplay(path);
  r.header.world.vanish_at_goal = true;     // other rules than the recording's
  r.episodes[0].steps[0].actions = {0, 3};  // drone 0 waits where it flew
  const ReplayCheck c = CheckReplay(r);
  EXPECT_FALSE(c.ok());
  EXPECT_NE(c.first_diff.find("episode 7 step 1: drone 0"), std::string::npos) << c.first_diff;
}

// A DRP world on a 10-unit square (speed 5: two steps per edge, drones between nodes at points).
std::shared_ptr<const Graph> DrpSquare() {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode({"", 10.0 * (i % 2), 10.0 * (i / 2)});
  g->AddEdge(0, 1, 10.0);
  g->AddEdge(1, 3, 10.0);
  g->AddEdge(3, 2, 10.0);
  g->AddEdge(2, 0, 10.0);
  return g;
}

TEST(Replay, DrpEpisodeRoundTripsAndChecks) {
  const std::string path = ::testing::TempDir() + "/drp-square.jsonl";
  ReplayHeader h;
  h.map = "drp-square";
  h.policy = "fixed";
  h.version = "test";
  h.graph = DrpSquare();
  h.world.rules = RuleSetKind::kDrp;
  h.world.vanish_at_goal = false;
  h.world.max_steps = 20;
  h.drp.collision = DrpCollision::kBounceback;
  const Task task{{0, 3}, {3, 0}};
  {
    ReplayWriter w(path, h);
    // Drone 0 flies 0->1->3, drone 1 flies 3->2->0; each edge takes two steps.
    FlyAndRecord(&w, h, 0, task, {{1, 2}, {1, 2}, {3, 0}, {3, 0}, {3, 0}});
  }
  const Replay r = ReadReplay(path);
  EXPECT_EQ(r.header.rules, "drp");
  EXPECT_EQ(r.header.world.rules, RuleSetKind::kDrp);
  EXPECT_EQ(r.header.drp.collision, DrpCollision::kBounceback);
  EXPECT_EQ(r.header.drp.speed, h.drp.speed);
  ASSERT_EQ(r.episodes.size(), 1u);
  ASSERT_GE(r.episodes[0].steps.size(), 2u);
  const ReplayDrpDrone& mid = r.episodes[0].steps[0].drp[0];  // halfway along 0->1
  EXPECT_EQ(mid.x, 5.0);
  EXPECT_EQ(mid.y, 0.0);
  EXPECT_EQ(mid.at, kNoNode);
  EXPECT_EQ(mid.target, 1);
  const ReplayCheck ok = CheckReplay(r);
  EXPECT_TRUE(ok.ok()) << ok.first_diff;
  EXPECT_EQ(ok.identical, 1);
  // A DRP point moved by a hundredth is caught and named.
  Replay bad = r;
  bad.episodes[0].steps[0].drp[1].x += 0.01;
  const ReplayCheck c = CheckReplay(bad);
  EXPECT_FALSE(c.ok());
  EXPECT_NE(c.first_diff.find("drone 1 DRP state"), std::string::npos) << c.first_diff;
  // A DRP file without its DRP state is refused by the reader.
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string stripped = text.str();
  const auto at = stripped.find(",\"drp\":[[");
  ASSERT_NE(at, std::string::npos);
  stripped.erase(at, stripped.find("]]", at) + 2 - at);
  EXPECT_THROW(ParseReplay(stripped, "stripped"), std::runtime_error);
  // A header claiming other rules than its world's is refused before a file is written.
  const std::string other = ::testing::TempDir() + "/claims-drp.jsonl";
  std::filesystem::remove(other);
  h.world.rules = RuleSetKind::kSkylane;
  h.rules = "drp";
  EXPECT_THROW(ReplayWriter(other, h), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(other));
}

TEST(Replay, ReaderRefusesBadInput) {
  const std::string good = Record(::testing::TempDir() + "/square3.jsonl");
  const std::string header = good.substr(0, good.find('\n') + 1);
  auto refused = [&](const std::string& text, const std::string& expect) {
    try {
      ParseReplay(text, "bad.jsonl");
      ADD_FAILURE() << "accepted: " << text.substr(0, 200);
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  refused("", "empty");
  refused("{\"format\":\"other\"}\n", "bad.jsonl:1: not a skylane.replay.v1");
  refused(header + "{\"episode\":0,\"starts\":[0.9],\"goals\":[3]}\n", "bad.jsonl:2: 'starts'");
  refused(header + "{\"episode\":0,\"starts\":[6.9e67],\"goals\":[3]}\n", "bad.jsonl:2: 'starts'");
  refused(header + "{\"episode\":0,\"starts\":[9],\"goals\":[3]}\n", "out of range");
  refused(header + std::string(40, '[') + "\n", "nested deeper");
  refused(header + "{\"episode\":0,\"starts\":[0],\"goals\":[3]}\n", "no end line");
  std::string tampered = header;
  const auto pos = tampered.find("\"map_hash\":\"") + 12;
  tampered[pos] = tampered[pos] == '0' ? '1' : '0';
  refused(tampered, "map_hash does not match");
}

// The first step line of `text` with its events replaced by `events` (a JSON array).
std::string WithEvents(const std::string& text, const std::string& events) {
  const size_t line = text.rfind('\n', text.find("\"t\":1,"));
  const size_t open = text.find("\"events\":[", line) + 9;
  int depth = 0;
  size_t close = open;
  for (; close < text.size(); ++close) {
    if (text[close] == '[') ++depth;
    if (text[close] == ']' && --depth == 0) break;
  }
  return text.substr(0, open) + events + text.substr(close + 1);
}

// skylane-render indexed the graph with an event's node: 2147483647 or -2^31 crashed it.
TEST(Replay, ReaderRefusesEventNodesOutsideTheGraph) {
  const std::string good = Record(::testing::TempDir() + "/square4.jsonl");
  ASSERT_NE(good.find("\"t\":1,"), std::string::npos) << good;
  ParseReplay(WithEvents(good, "[]"), "ok.jsonl");
  for (const std::string event :
       {R"(["vertex_collision",0,1,2147483647,-1])", R"(["vertex_collision",0,1,-2147483648,-1])",
        R"(["vertex_collision",0,1,4,-1])", R"(["vertex_collision",0,1,-1,-1])",
        R"(["arrived",0,-1,2147483647,-1])", R"(["edge_collision",0,1,-2147483648,1])",
        R"(["edge_collision",0,1,0,2147483647])", R"(["edge_collision",0,1,0,-1])"}) {
    try {
      ParseReplay(WithEvents(good, "[" + event + "]"), "bad.jsonl");
      ADD_FAILURE() << "accepted " << event;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.jsonl:3: 'node"), std::string::npos)
          << event << ": " << e.what();
    }
  }
  // An invalid action's node is the raw action the drone sent: any int32 (it waited).
  const Replay r = ParseReplay(
      WithEvents(
          good,
          R"([["invalid_action",0,-1,2147483647,-1],["invalid_action",1,-1,-2147483648,-1]])"),
      "raw.jsonl");
  ASSERT_EQ(r.episodes[0].steps[0].events.size(), 2u);
  EXPECT_EQ(r.episodes[0].steps[0].events[1].node, std::numeric_limits<int32_t>::min());
  EXPECT_FALSE(RenderEpisodeSvg(r, 0).empty());
}

TEST(Replay, AFifoOrDeviceIsRefusedWithoutReading) {
  testing_support::ExpectDevicesAndFifosRefused("replay-fifo.jsonl", "replay file",
                                                [](const std::string& path) { ReadReplay(path); });
  const std::string path = ::testing::TempDir() + "/square5.jsonl";
  const std::string text = Record(path);
  ReplayLimits small;
  small.max_bytes = static_cast<int64_t>(text.size()) - 1;
  try {
    ReadReplay(path, small);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is larger than " + std::to_string(text.size() - 1)),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(ReadReplay(path).episodes.size(), 1u);
}

// A lifelong episode (orders in the episode line, order events in every step) replays
// bit-identically, and a tampered order event or order is caught and named.
TEST(Replay, LifelongEpisodeRoundTripsAndChecks) {
  const std::string path = ::testing::TempDir() + "/lifelong-square.jsonl";
  auto paths = std::make_shared<const ShortestPaths>(Square());
  LifelongConfig lc;
  lc.orders = {Order{0, 0, 3, 0, -1}, Order{1, 2, 1, 2, 9}, Order{2, 4, 3, 0, -1}};
  lc.collisions = false;  // blind drivers: the free-flow ceiling's rules, recorded as such
  WorldConfig wc;
  wc.max_steps = 24;
  World world = MakeLifelongWorld(paths, wc, lc);
  world.Reset(Task{{0, 2}, {}});
  ReplayHeader h;
  h.map = "square";
  h.policy = "toward-goal";
  h.version = "test";
  h.graph = paths->graph_ptr();
  SetHeaderWorld(world, &h);
  EXPECT_TRUE(h.lifelong);
  {
    ReplayWriter w(path, h);
    w.BeginEpisode(0, world);
    while (!world.done()) {
      std::vector<NodeId> a;
      for (const DroneState& d : world.drones()) {
        a.push_back(!d.Active() || d.pos.OnEdge() || d.pos.node == d.goal
                        ? IdleAction(d)
                        : paths->NextHop(d.pos.node, d.goal));
      }
      const StepResult r = world.Step(a);
      w.Step(world, a, r);
    }
    w.EndEpisode(world);
    w.Close();
  }
  EXPECT_GT(LifelongOf(world)->stats().delivered, 0);
  const Replay r = ReadReplay(path);
  EXPECT_TRUE(r.header.lifelong);
  EXPECT_EQ(r.header.assigner, "nearest");
  EXPECT_FALSE(r.header.collisions);
  ASSERT_EQ(r.episodes.size(), 1u);
  EXPECT_EQ(r.episodes[0].orders, lc.orders);
  int order_events = 0;
  for (const ReplayStep& s : r.episodes[0].steps) order_events += s.orders.size();
  EXPECT_GT(order_events, 3);
  const ReplayCheck ok = CheckReplay(r);
  EXPECT_TRUE(ok.ok()) << ok.first_diff;
  EXPECT_EQ(ok.identical, 1);
  Replay bad = r;
  for (ReplayStep& s : bad.episodes[0].steps) {
    if (!s.orders.empty()) {
      s.orders[0].drone = 1 - s.orders[0].drone;
      break;
    }
  }
  const ReplayCheck c = CheckReplay(bad);
  EXPECT_FALSE(c.ok());
  EXPECT_NE(c.first_diff.find("order events"), std::string::npos) << c.first_diff;
  Replay moved = r;
  moved.episodes[0].orders[1].dropoff = 3;  // another order book: another episode
  EXPECT_FALSE(CheckReplay(moved).ok());
}

}  // namespace
}  // namespace skylane
