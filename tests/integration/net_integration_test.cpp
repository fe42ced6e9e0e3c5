// End to end on loopback: the real skylane-server, skylane-drone processes and the Python client.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "client/client.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/maps/map_file.h"
#include "proto/frame_codec.h"
#include "proto/wire.h"

extern char** environ;

namespace skylane {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A child process with stdout and stderr in files; killed (by its pid) if still running at the end.
class Process {
 public:
  Process(std::vector<std::string> argv, std::string out_path,
          std::vector<std::string> extra_env = {})
      : out_(std::move(out_path)) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, (out_ + ".err").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    std::vector<std::string> env_strings;
    for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
    for (auto& e : extra_env) env_strings.push_back(e);
    std::vector<char*> env;
    for (auto& e : env_strings) env.push_back(e.data());
    env.push_back(nullptr);
    const int rc = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), env.data());
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw std::runtime_error("cannot spawn " + argv[0]);
  }
  ~Process() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  // The exit code, or nullopt if still running after `timeout`.
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(20ms);
    }
  }
  void Signal(int sig) { kill(pid_, sig); }
  std::string out() const { return Slurp(out_); }
  std::string err() const { return Slurp(out_ + ".err"); }

 private:
  std::string out_;
  pid_t pid_ = -1;
  bool exited_ = false;
};

class Integration : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("skylane-it-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  // Starts skylane-server with `args` and waits for its "listening on" line.
  std::unique_ptr<Process> StartServer(std::vector<std::string> args) {
    args.insert(args.begin(), std::string(SKYLANE_BIN_DIR) + "/skylane-server");
    auto p = std::make_unique<Process>(args, Path("server.out"));
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string out = p->out();
      const auto at = out.find("listening on 127.0.0.1:");
      if (at != std::string::npos && out.find('\n', at) != std::string::npos) {
        port_ = static_cast<uint16_t>(std::stoi(out.substr(at + 23)));
        return p;
      }
      std::this_thread::sleep_for(20ms);
    }
    ADD_FAILURE() << "server did not start: " << p->err();
    return p;
  }
  std::unique_ptr<Process> Drone(const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), {std::string(SKYLANE_BIN_DIR) + "/skylane-drone", "--port",
                               std::to_string(port_), "--name", name, "--log-level", "warn"});
    return std::make_unique<Process>(args, Path(name + ".out"));
  }

  fs::path dir_;
  uint16_t port_ = 0;
};

client::ClientOptions Options(const std::string& name, wire::Role role) {
  client::ClientOptions o;
  o.name = name;
  o.role = role;
  return o;
}

TEST_F(Integration, TwoDroneProcessesAndAPythonClientFlyOneRoomWhileASecondRoomRuns) {
  {
    std::ofstream cfg(Path("rooms.json"));
    cfg << R"({"limits": {"step_timeout_ms": 5000},
               "rooms": [
                 {"name": "a", "map": "near-grid9", "num_drones": 3, "seed": 3,
                  "max_steps": 80, "max_episodes": 30},
                 {"name": "b", "map": "aoba18", "num_drones": 3, "seed": 4,
                  "max_steps": 400, "max_episodes": 20}]})";
  }
  auto server = StartServer({"--config", Path("rooms.json"), "--port", "0"});
  ASSERT_NE(port_, 0);

  // An observer records room b; a learner in room a relays a policy update to the drones.
  struct Recorded {
    Task task;
    std::vector<std::vector<NodeId>> actions;
    uint64_t hash = 0;
    bool aborted = false;
  };
  std::vector<Recorded> episodes_b;
  client::Client observer(Options("observer", wire::ROLE_OBSERVER));
  observer.Connect("127.0.0.1", port_);
  observer.Join("b");
  observer.on_episode_start = [&](const wire::EpisodeStart& s) {
    episodes_b.emplace_back();
    episodes_b.back().task.starts.assign(s.starts().begin(), s.starts().end());
    episodes_b.back().task.goals.assign(s.goals().begin(), s.goals().end());
  };
  observer.on_step_result = [&](const wire::StepResult& r) {
    episodes_b.back().actions.emplace_back(r.actions().begin(), r.actions().end());
  };
  observer.on_episode_end = [&](const wire::EpisodeEnd& e) {
    episodes_b.back().hash = e.transcript_hash();
    episodes_b.back().aborted = e.aborted();
  };
  std::string observer_error, learner_error;
  std::thread observe([&] {  // returns when room b closes
    try {
      observer.NextObservation();
    } catch (const std::exception& e) {
      observer_error = e.what();
    }
  });

  std::vector<wire::PolicyReport> reports;
  int learner_episodes = 0;
  client::Client learner(Options("learner", wire::ROLE_LEARNER));
  learner.Connect("127.0.0.1", port_);
  learner.Join("a");
  learner.on_episode_end = [&](const wire::EpisodeEnd&) {
    if (++learner_episodes == 2) learner.SendPolicyUpdate("skylane.search.v1", 7, "paper");
  };
  learner.on_policy_report = [&](const wire::PolicyReport& r) { reports.push_back(r); };
  std::thread learn([&] {
    try {
      learner.NextObservation();
    } catch (const std::exception& e) {
      learner_error = e.what();
    }
  });

  auto d1 = Drone("d1", {"--room", "a", "--drones", "1"});
  auto d2 = Drone("d2", {"--room", "a", "--drones", "1"});
  Process py({SKYLANE_PYTHON, std::string(SKYLANE_SOURCE_DIR) + "/client/python/example_agent.py",
              "--port", std::to_string(port_), "--room", "a", "--name", "py"},
             Path("py.out"), {std::string("SKYLANE_PB2_DIR=") + SKYLANE_PB2_DIR});
  auto d3 = Drone("d3", {"--room", "b", "--drones", "3"});

  bool all_finished = true;
  for (auto* p : {d1.get(), d2.get(), &py, d3.get()}) {
    const auto rc = p->Wait(180s);
    EXPECT_TRUE(rc.has_value()) << "a client did not finish: " << p->err();
    if (!rc) {
      all_finished = false;
      continue;
    }
    EXPECT_EQ(*rc, 0) << p->out() << p->err();
  }
  if (!all_finished) server->Signal(SIGTERM);  // the goodbye ends the observer and learner
  observe.join();
  learn.join();
  ASSERT_TRUE(all_finished);
  EXPECT_EQ(observer_error, "");
  EXPECT_EQ(learner_error, "");
  EXPECT_NE(d1->out().find(": 30 episodes"), std::string::npos) << d1->out();
  EXPECT_NE(d2->out().find(": 30 episodes"), std::string::npos) << d2->out();
  EXPECT_NE(d3->out().find(": 20 episodes"), std::string::npos) << d3->out();
  EXPECT_NE(py.out().find(": 30 episodes"), std::string::npos) << py.out() << py.err();
  EXPECT_NE(d1->out().find("room a closed: finished 30 episode(s)"), std::string::npos);
  // Both C++ drones took the relayed policy and report the version they hold.
  EXPECT_NE(d1->out().find("policy skylane.search.v1 v7"), std::string::npos) << d1->out();
  EXPECT_NE(d2->out().find("policy skylane.search.v1 v7"), std::string::npos) << d2->out();
  ASSERT_EQ(reports.size(), 2u);
  for (const auto& r : reports) {
    EXPECT_TRUE(r.accepted());
    EXPECT_EQ(r.version(), 7u);
  }

  // Room b's transcript equals an in-process World's for the same seed and actions.
  ASSERT_EQ(episodes_b.size(), 20u);
  const Map map = LoadMap(ResolveMapPath("aoba18"));
  World world(map.graph, WorldConfig{.vanish_at_goal = true,
                                     .on_collision = CollisionMode::kEndEpisode,
                                     .max_steps = 400});
  for (std::size_t k = 0; k < episodes_b.size(); ++k) {
    const auto& e = episodes_b[k];
    ASSERT_FALSE(e.aborted);
    ASSERT_EQ(e.task, GenerateTask(map.graph->NumNodes(), 3, 4, k));
    world.Reset(e.task);
    wire::TranscriptHash hash;
    for (const auto& actions : e.actions) hash.Add(world.Step(actions));
    EXPECT_TRUE(world.done());
    EXPECT_EQ(hash.value(), e.hash) << "episode " << k;
  }

  server->Signal(SIGTERM);
  const auto rc = server->Wait(20s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0);
  const std::string log = server->err();
  EXPECT_NE(log.find("shutting down (SIGTERM)"), std::string::npos);
  // Room b's first 10 episodes are logged one by one, the others in summary lines.
  EXPECT_NE(log.find("room b: episode 9 "), std::string::npos);
  EXPECT_TRUE(std::regex_search(log, std::regex(R"(room b: episodes? (\d+-)?19[: ])"))) << log;
  EXPECT_EQ(log.find(" error "), std::string::npos) << log;
}

// A hostile learner cannot disable drone processes: a 34-byte DQN update declaring a huge layer
// and malformed search updates with non-UTF-8 bytes are refused by each drone at once (reports in
// printable text, never counted against the drones), and the room keeps its pace.
TEST_F(Integration, DronesKeepFlyingWhileALearnerSendsOversizedAndMalformedUpdates) {
  {
    std::ofstream cfg(Path("rooms.json"));
    cfg << R"({"limits": {"step_timeout_ms": 2000},
               "rooms": [{"name": "a", "map": "near-grid9", "num_drones": 2, "seed": 5,
                          "max_episodes": 40}]})";
  }
  auto server = StartServer({"--port", "0", "--config", Path("rooms.json")});
  ASSERT_NE(port_, 0);
  client::Client learner(Options("hostile", wire::ROLE_LEARNER));
  learner.Connect("127.0.0.1", port_);
  learner.Join("a");
  std::vector<wire::PolicyReport> reports;
  int episodes = 0;
  learner.on_policy_report = [&](const wire::PolicyReport& r) { reports.push_back(r); };
  learner.on_episode_end = [&](const wire::EpisodeEnd&) {
    if (++episodes != 2) return;
    std::string bomb("SKYDQN01", 8);  // version 1, no metadata, 2 layers of 2^30 - 1, 2 bytes
    const uint32_t version = 1, layers = 2;
    const uint64_t meta = 0;
    const int32_t huge = (1 << 30) - 1;
    bomb.append(reinterpret_cast<const char*>(&version), 4);
    bomb.append(reinterpret_cast<const char*>(&meta), 8);
    bomb.append(reinterpret_cast<const char*>(&layers), 4);
    bomb.append(reinterpret_cast<const char*>(&huge), 4);
    bomb.append(reinterpret_cast<const char*>(&huge), 4);
    bomb.append(2, '\0');
    learner.SendPolicyUpdate("skylane.dqn.v1", 1, bomb);
    for (int i = 0; i < 18; ++i) {
      learner.SendPolicyUpdate("skylane.search.v1", 2 + i, std::string("\xff\xfe rule \x80", 9));
    }
  };
  const auto start = std::chrono::steady_clock::now();
  auto d1 = Drone("d1", {"--room", "a", "--drones", "1"});
  auto d2 = Drone("d2", {"--room", "a", "--drones", "1"});
  std::string learner_error;
  std::thread listen([&] {
    try {
      learner.NextObservation();  // returns when room a closes
    } catch (const std::exception& e) {
      learner_error = e.what();
    }
  });
  for (auto* p : {d1.get(), d2.get()}) {
    const auto rc = p->Wait(120s);
    ASSERT_TRUE(rc.has_value()) << p->err();
    EXPECT_EQ(*rc, 0) << p->out() << p->err();
  }
  listen.join();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(learner_error, "");
  EXPECT_NE(d1->out().find(": 40 episodes"), std::string::npos) << d1->out();
  EXPECT_NE(d2->out().find(": 40 episodes"), std::string::npos) << d2->out();
  // 40 short episodes take well under a second of stepping; one step per 2 s would take minutes.
  EXPECT_LT(seconds, 60.0);
  ASSERT_EQ(reports.size(), 2u * 19u);
  for (const auto& r : reports) {
    EXPECT_FALSE(r.accepted());
    for (char c : r.detail()) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << r.detail();
  }
  server->Signal(SIGTERM);
  ASSERT_TRUE(server->Wait(20s).has_value());
  const std::string log = server->err();
  EXPECT_EQ(log.find("MALFORMED_FRAME"), std::string::npos) << log;
}

// A drone process stopped with SIGSTOP (socket open) loses its drone after the configured number
// of step timeouts; another process takes the drone over and the room finishes.
TEST_F(Integration, StoppedDroneProcessIsEvictedAndItsDroneTakenOver) {
  {
    std::ofstream cfg(Path("rooms.json"));
    // Margins for a busy machine: a 300 ms step timeout, so the steady drone is not evicted when
    // it is slow, and 400 episodes, so the room is still open when the taker joins.
    cfg << R"({"limits": {"step_timeout_ms": 300, "evict_after_timeouts": 3},
               "rooms": [{"name": "a", "map": "near-grid9", "num_drones": 2, "seed": 5,
                          "max_episodes": 400}]})";
  }
  auto server = StartServer({"--port", "0", "--config", Path("rooms.json")});
  ASSERT_NE(port_, 0);
  auto stopped = Drone("stopped", {"--room", "a", "--drone-ids", "0"});
  auto steady = Drone("steady", {"--room", "a", "--drone-ids", "1"});
  // Let the room run, then stop the first process.
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (server->err().find("room a: episode 2 ") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  stopped->Signal(SIGSTOP);
  while (server->err().find("missed 3 steps in a row") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_NE(server->err().find("missed 3 steps in a row"), std::string::npos) << server->err();
  auto taker = Drone("taker", {"--room", "a", "--drone-ids", "0", "--wait", "5"});
  for (auto* p : {steady.get(), taker.get()}) {
    const auto rc = p->Wait(120s);
    ASSERT_TRUE(rc.has_value()) << p->err();
    EXPECT_EQ(*rc, 0) << p->out() << p->err();
  }
  EXPECT_NE(taker->out().find("room a closed"), std::string::npos) << taker->out();
  stopped->Signal(SIGCONT);
  stopped->Signal(SIGKILL);
  server->Signal(SIGTERM);
  ASSERT_TRUE(server->Wait(20s).has_value());
}

TEST_F(Integration, BareServerRunsTheDefaultRoomAndSaysGoodbyeOnSigint) {
  auto server = StartServer({"--port", "0"});
  ASSERT_NE(port_, 0);
  client::Client watcher(Options("watcher", wire::ROLE_OBSERVER));
  const auto& welcome = watcher.Connect("127.0.0.1", port_);
  ASSERT_EQ(welcome.rooms_size(), 1);
  EXPECT_EQ(welcome.rooms(0).config().name(), "default");
  EXPECT_EQ(welcome.rooms(0).config().num_drones(), 3);
  EXPECT_EQ(welcome.limits().max_frame_size(), kDefaultMaxFrameSize);
  std::vector<std::string> maps(welcome.maps().begin(), welcome.maps().end());
  for (const char* m : {"aoba18", "aoba43", "near-grid20", "near-grid9"}) {
    EXPECT_NE(std::find(maps.begin(), maps.end(), m), maps.end()) << m;
  }
  watcher.Join("default");
  auto drone = Drone("fleet", {"--drones", "3", "--episodes", "5"});
  const auto rc = drone->Wait(60s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0) << drone->err();
  EXPECT_NE(drone->out().find(": 5 episodes"), std::string::npos) << drone->out();
  // A drone started before its room exists waits for it (--wait), then flies.
  auto late = Drone("late", {"--room", "late", "--episodes", "2", "--wait", "30"});
  std::this_thread::sleep_for(300ms);
  client::Client creator(Options("creator", wire::ROLE_OBSERVER));
  creator.Connect("127.0.0.1", port_);
  wire::RoomConfig late_room;
  late_room.set_name("late");
  late_room.set_map("near-grid9");
  late_room.set_num_drones(1);
  creator.Create(late_room);
  const auto late_rc = late->Wait(60s);
  ASSERT_TRUE(late_rc.has_value());
  EXPECT_EQ(*late_rc, 0) << late->err();
  EXPECT_NE(late->out().find(": 2 episodes"), std::string::npos) << late->out();
  // A drone that is still flying when the server stops is told goodbye and exits cleanly.
  auto stayer = Drone("stayer", {"--drones", "3"});
  auto stayer_flies = [&] {
    std::istringstream log(server->err());
    for (std::string line; std::getline(log, line);) {
      if (line.find("stayer@") != std::string::npos && line.find("claimed") != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!stayer_flies() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(stayer_flies()) << server->err();
  server->Signal(SIGINT);
  EXPECT_FALSE(watcher.NextObservation().has_value());
  EXPECT_NE(watcher.end_reason().find("SIGINT"), std::string::npos) << watcher.end_reason();
  const auto src = server->Wait(20s);
  ASSERT_TRUE(src.has_value());
  EXPECT_EQ(*src, 0);
  const auto stayer_rc = stayer->Wait(20s);
  ASSERT_TRUE(stayer_rc.has_value());
  EXPECT_EQ(*stayer_rc, 0) << stayer->err();
  EXPECT_NE(stayer->out().find("SIGINT"), std::string::npos) << stayer->out();
}

TEST_F(Integration, HelpDocumentsEveryFlag) {
  Process help({std::string(SKYLANE_BIN_DIR) + "/skylane-server", "--help"}, Path("help.out"));
  ASSERT_EQ(help.Wait(10s), std::optional<int>(0));
  for (const char* flag : {"--host", "--port", "--config", "--maps-dir", "--max-frame-size",
                           "--max-connections", "--max-rooms", "--step-timeout-ms", "--log-level",
                           "--metrics-port", "--metrics-host", "--drain-seconds"}) {
    EXPECT_NE(help.out().find(flag), std::string::npos) << flag;
  }
  Process drone({std::string(SKYLANE_BIN_DIR) + "/skylane-drone", "--list-formats"},
                Path("formats.out"));
  ASSERT_EQ(drone.Wait(10s), std::optional<int>(0));
  EXPECT_NE(drone.out().find("skylane.search.v1"), std::string::npos);
  Process bad({std::string(SKYLANE_BIN_DIR) + "/skylane-server", "--config", Path("missing.json"),
               "--port", "0"},
              Path("bad.out"));
  const auto rc = bad.Wait(10s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_NE(*rc, 0);
  EXPECT_NE(bad.err().find("missing.json"), std::string::npos) << bad.err();
}

}  // namespace
}  // namespace skylane
