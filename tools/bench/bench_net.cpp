// skylane-bench-net: what the network costs. Starts a skylane-server child process on loopback
// (port 0), then (1) the same 3-drone search episodes in process and over the server with 3
// clients, and (2) one room of 100 search drones over 10 clients (--big-drones, --big-clients):
// actions/s, step period percentiles, the server's CPU (from /proc/PID/stat) and the clients'
// (this process). --observations picks the messages the clients ask for (protocol 1.4: swarm
// observations, with deltas by default; per_drone = an Observation per drone, as before 1.4).
// Bounded: a fixed number of episodes and a wall-clock guard. Prints one JSON object per figure
// (and appends them to --jsonl).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/client.h"
#include "common/core/cpu_clock.h"
#include "common/core/stats.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/maps/map_file.h"
#include "common/maps/map_generator.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/policy/search_policy.h"

extern char** environ;

namespace skylane::bench {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct Percentiles {
  double median = 0, p90 = 0, p99 = 0, mean = 0;
  size_t n = 0;
};
Percentiles Summarise(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  p.median = Median(v);
  p.p90 = Percentile(v, 0.9);
  p.p99 = Percentile(v, 0.99);
  double s = 0;
  for (double x : v) s += x;
  p.mean = s / v.size();
  return p;
}

// The child server process; SIGTERM on destruction.
class ServerProcess {
 public:
  ServerProcess(const std::string& binary, const std::string& config, const std::string& log,
                const std::vector<std::string>& extra = {}) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    posix_spawn_file_actions_addclose(&fa, out[0]);
    posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> args = {binary, "--config",    config, "--port",
                                     "0",    "--log-level", "warn"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, binary.c_str(), &fa, nullptr, argv.data(), environ) != 0) {
      throw std::runtime_error("cannot start " + binary);
    }
    posix_spawn_file_actions_destroy(&fa);
    close(out[1]);
    // "skylane-server listening on 127.0.0.1:PORT"
    FILE* f = fdopen(out[0], "r");
    char line[512];
    while (fgets(line, sizeof line, f)) {
      const std::string s(line);
      const auto colon = s.rfind(':');
      if (s.find("listening on") != std::string::npos && colon != std::string::npos) {
        port_ = static_cast<uint16_t>(std::stoi(s.substr(colon + 1)));
        break;
      }
    }
    out_ = f;
    if (port_ == 0)
      throw std::runtime_error("skylane-server did not report its port (see " + log + ")");
  }
  ~ServerProcess() {
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    if (out_) fclose(out_);
  }
  uint16_t port() const { return port_; }
  // utime + stime of the server in seconds, from /proc/PID/stat.
  double CpuSeconds() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::istringstream rest(all.substr(all.rfind(')') + 2));
    std::string field;
    double ticks = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i == 14 || i == 15) ticks += std::stod(field);
    }
    return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
  }

 private:
  pid_t pid_ = -1;
  uint16_t port_ = 0;
  FILE* out_ = nullptr;
};

// A search-drone client: joins `room`, claims `count` drones, flies them until the room closes
// or `stop` is set. Client 0 of a run records the arrival time of every StepResult.
struct DroneClientStats {
  int64_t actions = 0;
  int64_t episodes = 0;
  std::vector<double> step_periods_us;  // consecutive StepResults of one episode
  std::string error;
};

// search = true: one SearchPolicy per drone; false: every drone waits where it is (the cheapest
// client, so that the server and the protocol are what is measured).
void RunDroneClient(uint16_t port, const std::string& room_name, int count, bool record,
                    bool search, const std::atomic<bool>& stop, DroneClientStats* stats,
                    int busy_poll_us, wire::ObservationMode observations) {
  try {
    client::ClientOptions o;
    o.name = "bench-drone";
    o.observations = observations;
    o.step_result_drones = false;  // the bench reads no drone of a StepResult
    o.busy_poll = std::chrono::microseconds(busy_poll_us);
    o.should_stop = [&] { return stop.load(); };
    client::Client c(o);
    c.Connect("127.0.0.1", port);
    const client::RoomHandle room = c.Join(room_name);
    auto paths = std::make_shared<const ShortestPaths>(room.graph);
    SearchConfig sc;
    sc.vanish_at_goal = room.info.config().vanish_at_goal();
    Clock::time_point last{};
    bool have_last = false;
    c.on_step_result = [&](const wire::StepResult&) {
      if (!record) return;
      const auto now = Clock::now();
      if (have_last) {
        stats->step_periods_us.push_back(
            std::chrono::duration<double, std::micro>(now - last).count());
      }
      last = now;
      have_last = true;
    };
    c.on_episode_end = [&](const wire::EpisodeEnd&) {
      ++stats->episodes;
      have_last = false;
    };
    c.Claim(count);
    std::map<DroneId, std::unique_ptr<SearchPolicy>> by_drone;
    while (auto obs = c.NextObservation()) {
      if (search) {
        auto& p = by_drone[obs->drone];
        if (!p) p = std::make_unique<SearchPolicy>(paths, sc);
        c.Act(*obs, p->Act(obs->view()));
      } else {
        c.Act(*obs, obs->view().me().pos.node);
      }
      ++stats->actions;
    }
    c.Goodbye("done");
  } catch (const std::exception& e) {
    stats->error = e.what();
  }
}

// Reads exactly n bytes; `spin`: non-blocking reads in a loop instead of sleeping in recv.
bool ReadExactly(int fd, char* buf, int n, bool spin) {
  int got = 0;
  while (got < n) {
    const ssize_t r = recv(fd, buf + got, n - got, spin ? MSG_DONTWAIT : MSG_WAITALL);
    if (r > 0) {
      got += static_cast<int>(r);
    } else if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
      continue;
    } else {
      return false;
    }
  }
  return true;
}

// The floor any TCP lockstep pays here: a 16-byte ping-pong between two threads over loopback
// (TCP_NODELAY), round-trip microseconds; `spin`: both sides busy-poll instead of sleeping.
std::vector<double> LoopbackPingPong(int rounds, bool spin) {
  int listener = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len);
  listen(listener, 1);
  std::thread echo([&] {
    int c = accept(listener, nullptr, nullptr);
    int one = 1;
    setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    char buf[16];
    for (int i = 0; i < rounds; ++i) {
      if (!ReadExactly(c, buf, sizeof buf, spin)) break;
      send(c, buf, sizeof buf, 0);
    }
    close(c);
  });
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  std::vector<double> rtt;
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    char buf[16] = {};
    for (int i = 0; i < rounds; ++i) {
      const auto t0 = Clock::now();
      send(fd, buf, sizeof buf, 0);
      if (!ReadExactly(fd, buf, sizeof buf, spin)) break;
      rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
  }
  close(fd);
  echo.join();
  close(listener);
  return rtt;
}

// In process: the same episodes (same map, seed, drones) with World + SearchPolicy.
nlohmann::json InProcess(const Map& map, int drones, uint64_t seed, int episodes,
                         std::vector<double>* step_us, double* seconds) {
  auto paths = std::make_shared<const ShortestPaths>(map.graph);
  WorldConfig wc;
  wc.max_steps = DefaultMaxSteps(*paths);
  World world(map.graph, wc);
  std::vector<std::unique_ptr<SearchPolicy>> policies;
  for (int i = 0; i < drones; ++i) policies.push_back(std::make_unique<SearchPolicy>(paths));
  std::vector<NodeId> actions(drones);
  int64_t steps = 0;
  const auto t0 = Clock::now();
  for (int ep = 0; ep < episodes; ++ep) {
    world.Reset(GenerateTask(map.graph->NumNodes(), drones, seed, ep));
    while (!world.done()) {
      const auto s0 = Clock::now();
      for (int i = 0; i < drones; ++i) {
        actions[i] = world.drones()[i].Active() ? policies[i]->Act(Observe(world, i)) : kNoNode;
      }
      world.Step(actions);
      step_us->push_back(std::chrono::duration<double, std::micro>(Clock::now() - s0).count());
      ++steps;
    }
  }
  *seconds = Seconds(t0, Clock::now());
  return {{"steps", steps}};
}

}  // namespace
}  // namespace skylane::bench

int main(int argc, char** argv) {
  using namespace skylane;
  using namespace skylane::bench;
  CLI::App app{"skylane-bench-net: network cost over loopback (starts its own skylane-server)"};
  std::string server_bin, jsonl, map3 = "aoba43", observations = "swarm_deltas",
                                 big_runs = "wait,search";
  int episodes = 200, quick = 0, big_seconds = 10, busy_poll_us = 50, big_drones = 100,
      big_clients = 10, big_nodes = 1000, skip_small = 0, rooms_seconds = 0, rooms_max = 2;
  std::string small_clients = "3,1", server_args, rooms_io_threads;
  app.add_option("--server", server_bin, "skylane-server binary (default: beside this one)");
  app.add_option("--map", map3, "map of the 3-drone room (default aoba43)");
  app.add_option("--episodes", episodes, "episodes of the 3-drone comparison")
      ->check(CLI::PositiveNumber);
  app.add_option("--big-seconds", big_seconds, "wall-clock length of each 100-drone run");
  app.add_option("--busy-poll-us", busy_poll_us,
                 "busy-poll window of the server and clients in the busy-polling runs")
      ->check(CLI::PositiveNumber);
  app.add_option("--quick", quick, "1 = short run");
  app.add_option("--observations", observations,
                 "messages the clients ask for: swarm_deltas (default), swarm, per_drone")
      ->check(CLI::IsMember({"swarm_deltas", "swarm", "per_drone"}));
  app.add_option("--big-drones", big_drones, "drones of the big room (default 100)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--big-clients", big_clients, "clients flying the big room (default 10)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--big-nodes", big_nodes, "nodes of the big room's road map (default 1000)")
      ->check(CLI::Range(10, 1000000));
  app.add_option("--big-runs", big_runs,
                 "big-room runs, comma-separated: wait (clients that only wait), search");
  app.add_option("--skip-small", skip_small, "1 = skip the loopback floor and 3-drone figures");
  app.add_option("--small-clients", small_clients,
                 "topologies of the 3-drone figures, comma-separated clients: 3 (one drone "
                 "each), 1 (one client flying all three); default 3,1");
  app.add_option("--rooms-seconds", rooms_seconds,
                 "length of each multi-room run (0 = none): 1..--rooms-max rooms of 3 search "
                 "drones on the 3-drone map, one client flying each room, rooms stepping at once");
  app.add_option("--rooms-max", rooms_max, "most rooms of the multi-room runs (default 2)")
      ->check(CLI::Range(1, 16));
  app.add_option("--rooms-io-threads", rooms_io_threads,
                 "the multi-room runs on a server of their own per value, started with "
                 "--io-threads N (comma-separated, e.g. \"1,2\": the single loop against 2 "
                 "threads); default: on the main server (--server-args decide)");
  app.add_option("--server-args", server_args,
                 "extra skylane-server arguments, space-separated (e.g. \"--io-threads 2\")");
  app.add_option("--jsonl", jsonl, "append the figures to this file");
  CLI11_PARSE(app, argc, argv);
  std::vector<std::string> extra_args;
  {
    std::istringstream words(server_args);
    for (std::string w; words >> w;) extra_args.push_back(w);
  }
  std::vector<int> topologies;
  {
    std::istringstream items(small_clients);
    for (std::string item; std::getline(items, item, ',');) {
      if (item != "1" && item != "3")
        throw std::runtime_error("bench_net.cpp: --small-clients: '" + item + "' is not 1 or 3");
      topologies.push_back(std::stoi(item));
    }
  }
  if (quick) {
    episodes = std::min(episodes, 30);
    big_seconds = std::min(big_seconds, 3);
  }
  const wire::ObservationMode mode = observations == "per_drone" ? wire::OBSERVE_PER_DRONE
                                     : observations == "swarm"   ? wire::OBSERVE_SWARM
                                                                 : wire::OBSERVE_SWARM_DELTAS;
  if (server_bin.empty()) {
    server_bin =
        (fs::path(fs::canonical("/proc/self/exe")).parent_path() / "skylane-server").string();
  }
  std::vector<nlohmann::json> figures;
  auto emit = [&](nlohmann::json j) {
    std::cout << j.dump() << std::endl;
    figures.push_back(std::move(j));
  };

  // Maps: the shipped ones plus a generated 1,000-node road map for the 100-drone room.
  const fs::path dir =
      fs::temp_directory_path() / ("skylane-bench-net-" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(SKYLANE_MAPS_DIR)) {
    if (e.path().extension() == ".json") fs::copy_file(e.path(), dir / e.path().filename());
  }
  GenerateOptions go;
  go.kind = MapKind::kRoad;
  go.nodes = big_nodes;
  go.seed = 7;
  Map big = GenerateMap(go);
  const std::string big_map = "bench-road" + std::to_string(big_nodes);
  big.name = big_map;
  SaveMap(big, (dir / (big_map + ".json")).string());
  nlohmann::json config = {
      {"maps_dir", dir.string()},
      {"limits",
       {{"max_drones_per_room", std::max(128, big_drones)},
        {"step_timeout_ms", 5000},
        {"max_connections", std::max(64, big_clients + 8)}}},
      {"rooms",
       {{{"name", "r3"}, {"map", map3}, {"num_drones", 3}, {"seed", 1}, {"max_episodes", episodes}},
        {{"name", "r3one"},
         {"map", map3},
         {"num_drones", 3},
         {"seed", 1},
         {"max_episodes", episodes}},
        {{"name", "r100w"},
         {"map", big_map},
         {"num_drones", big_drones},
         {"seed", 1},
         {"on_collision", "remove_drones"}},
        {{"name", "r100s"},
         {"map", big_map},
         {"num_drones", big_drones},
         {"seed", 1},
         {"on_collision", "remove_drones"}}}}};
  for (int k = 0; k < rooms_max; ++k) {  // the multi-room runs: endless 3-drone rooms
    config["rooms"].push_back(
        {{"name", "m" + std::to_string(k)}, {"map", map3}, {"num_drones", 3}, {"seed", 1 + k}});
  }
  std::ofstream(dir / "server.json") << config.dump(2);

  int rc = 0;
  try {
    ServerProcess server(server_bin, (dir / "server.json").string(), (dir / "server.log").string(),
                         extra_args);

    // 0. The loopback floor on this machine.
    for (const bool spin : {false, true}) {
      if (skip_small) break;
      const Percentiles pp = Summarise(LoopbackPingPong(quick ? 2000 : 10000, spin));
      emit({{"figure", "loopback TCP ping-pong (floor)"},
            {"busy_poll", spin},
            {"rtt_us_median", pp.median},
            {"rtt_us_p99", pp.p99}});
    }

    // 1. 3 search drones: in process vs 3 clients over loopback.
    const Map map = LoadMap(ResolveMapPath(map3));
    std::vector<double> local_step_us;
    double local_s = 0;
    const auto local = InProcess(map, 3, 1, episodes, &local_step_us, &local_s);
    const Percentiles lp = Summarise(local_step_us);

    // The same episodes over the server: 3 clients flying one drone each (3 threads), and one
    // client flying all three (as `skylane-drone --drone-ids 0,1,2` does); each with the
    // default blocking server and clients, then with busy polling on both sides (a second server
    // started with busy_poll_us, clients with ClientOptions::busy_poll).
    nlohmann::json busy_config = config;
    busy_config["busy_poll_us"] = busy_poll_us;
    busy_config["rooms"] = nlohmann::json::array({config["rooms"][0], config["rooms"][1]});
    std::ofstream(dir / "server-busy.json") << busy_config.dump(2);
    for (const int busy : {0, busy_poll_us}) {
      if (skip_small) break;
      std::unique_ptr<ServerProcess> busy_server;
      if (busy > 0) {
        busy_server =
            std::make_unique<ServerProcess>(server_bin, (dir / "server-busy.json").string(),
                                            (dir / "server-busy.log").string(), extra_args);
      }
      ServerProcess& srv = busy > 0 ? *busy_server : server;
      for (const int clients : topologies) {
        const std::string room_name = clients == 3 ? "r3" : "r3one";
        std::atomic<bool> stop{false};
        std::vector<DroneClientStats> st(clients);
        const double cpu0 = srv.CpuSeconds();
        const double ccpu0 = ProcessCpuSeconds();
        const auto t0 = Clock::now();
        {
          std::vector<std::thread> th;
          for (int i = 0; i < clients; ++i) {
            th.emplace_back(RunDroneClient, srv.port(), room_name, 3 / clients, i == 0, true,
                            std::cref(stop), &st[i], busy, mode);
          }
          std::thread guard([&] {
            for (int i = 0; i < 1200 && !stop; ++i)
              std::this_thread::sleep_for(std::chrono::milliseconds(100));
            stop = true;  // 120 s at most
          });
          for (auto& t : th) t.join();
          stop = true;
          guard.join();
        }
        const double net_s = Seconds(t0, Clock::now());
        const double net_cpu = srv.CpuSeconds() - cpu0;
        const double client_cpu = ProcessCpuSeconds() - ccpu0;
        for (auto& s : st) {
          if (!s.error.empty()) std::cerr << "client error: " << s.error << "\n";
        }
        const Percentiles np = Summarise(st[0].step_periods_us);
        const int64_t net_episodes = st[0].episodes;
        emit({{"figure", "3-drone search episodes, " + map3},
              {"observations", observations},
              {"clients", clients},
              {"drones_per_client", 3 / clients},
              {"busy_poll_us", busy},
              {"in_process_episodes_per_s", episodes / local_s},
              {"network_episodes_per_s", net_episodes / net_s},
              {"network_episodes", net_episodes},
              {"in_process_step_us_median", lp.median},
              {"in_process_step_us_p99", lp.p99},
              {"network_step_us_median", np.median},
              {"network_step_us_p99", np.p99},
              {"added_us_per_step_median", np.median - lp.median},
              {"added_us_per_step_p99", np.p99 - lp.p99},
              {"server_cpu_percent", 100.0 * net_cpu / net_s},
              {"clients_cpu_percent", 100.0 * client_cpu / net_s},
              {"steps_in_process", local["steps"]}});
      }
    }

    // 1a. Rooms stepping at once: k rooms of 3 search drones, one client (thread) flying each,
    // for rooms_seconds; actions/s of all rooms together against one room's. With
    // --rooms-io-threads, on a server per thread count (k = 1.. on each).
    std::vector<std::string> thread_counts;
    {
      std::istringstream items(rooms_io_threads);
      for (std::string item; std::getline(items, item, ',');) thread_counts.push_back(item);
      if (thread_counts.empty()) thread_counts.push_back("");  // the main server
    }
    for (const std::string& io_threads : thread_counts) {
      std::unique_ptr<ServerProcess> rooms_server;
      std::string rooms_args = server_args;
      if (!io_threads.empty()) {
        std::vector<std::string> args = extra_args;
        args.insert(args.end(), {"--io-threads", io_threads});
        rooms_args += (rooms_args.empty() ? "" : " ") + std::string("--io-threads ") + io_threads;
        rooms_server = std::make_unique<ServerProcess>(
            server_bin, (dir / "server.json").string(),
            (dir / ("server-rooms-" + io_threads + ".log")).string(), args);
      }
      ServerProcess& rsrv = rooms_server ? *rooms_server : server;
      double one_room_actions = 0;
      for (int k = 1; rooms_seconds > 0 && k <= rooms_max; ++k) {
        std::vector<DroneClientStats> rs(k);
        std::atomic<bool> stop_rooms{false};
        const double rcpu0 = rsrv.CpuSeconds();
        const double ccpu0 = ProcessCpuSeconds();
        const auto r0 = Clock::now();
        {
          std::vector<std::thread> th;
          for (int i = 0; i < k; ++i) {
            th.emplace_back(RunDroneClient, rsrv.port(), "m" + std::to_string(i), 3, i == 0, true,
                            std::cref(stop_rooms), &rs[i], 0, mode);
          }
          std::this_thread::sleep_for(std::chrono::seconds(rooms_seconds));
          stop_rooms = true;
          for (auto& t : th) t.join();
        }
        const double rooms_s = Seconds(r0, Clock::now());
        const double rooms_cpu = rsrv.CpuSeconds() - rcpu0;
        const double client_cpu = ProcessCpuSeconds() - ccpu0;
        int64_t actions = 0;
        std::vector<double> per_room;
        for (auto& s : rs) {
          actions += s.actions;
          per_room.push_back(s.actions / rooms_s);
          if (!s.error.empty()) std::cerr << "client error: " << s.error << "\n";
        }
        if (k == 1) one_room_actions = actions / rooms_s;
        const Percentiles rp = Summarise(rs[0].step_periods_us);
        emit({{"figure", std::to_string(k) + " room(s) of 3 search drones at once, " + map3},
              {"server_args", rooms_args},
              {"io_threads", io_threads.empty() ? "default" : io_threads},
              {"rooms", k},
              {"actions_per_s", actions / rooms_s},
              {"actions_per_s_per_room", per_room},
              {"speedup_vs_one_room",
               one_room_actions > 0 ? actions / rooms_s / one_room_actions : 0},
              {"room0_step_us_median", rp.median},
              {"room0_step_us_p99", rp.p99},
              {"server_cpu_percent", 100.0 * rooms_cpu / rooms_s},
              {"clients_cpu_percent", 100.0 * client_cpu / rooms_s},
              {"seconds", rooms_s}});
      }
    }

    // 2. 100 drones over 10 clients on a 1,000-node road map, for big_seconds each: clients that
    // only wait (the server's and the protocol's throughput), then search drones.
    for (const bool search : {false, true}) {
      if (big_runs.find(search ? "search" : "wait") == std::string::npos) continue;
      const std::string room_name = search ? "r100s" : "r100w";
      std::vector<DroneClientStats> bs(big_clients);
      std::atomic<bool> stop_big{false};
      const double bcpu0 = server.CpuSeconds();
      const double ccpu0 = ProcessCpuSeconds();
      const auto b0 = Clock::now();
      {
        std::vector<std::thread> th;
        for (int i = 0; i < big_clients; ++i) {
          th.emplace_back(RunDroneClient, server.port(), room_name,
                          big_drones / big_clients + (i < big_drones % big_clients ? 1 : 0), i == 0,
                          search, std::cref(stop_big), &bs[i], 0, mode);
        }
        std::this_thread::sleep_for(std::chrono::seconds(big_seconds));
        stop_big = true;
        for (auto& t : th) t.join();
      }
      const double big_s = Seconds(b0, Clock::now());
      const double big_cpu = server.CpuSeconds() - bcpu0;
      const double client_cpu = ProcessCpuSeconds() - ccpu0;
      int64_t actions = 0;
      for (auto& s : bs) {
        actions += s.actions;
        if (!s.error.empty()) std::cerr << "client error: " << s.error << "\n";
      }
      const Percentiles bp = Summarise(bs[0].step_periods_us);
      emit({{"figure", std::to_string(big_drones) + " drones over " + std::to_string(big_clients) +
                           " clients, road" + std::to_string(big_nodes) + ", " +
                           (search ? "search drones" : "waiting drones")},
            {"observations", observations},
            {"actions_per_s", actions / big_s},
            {"steps", bp.n + 1},
            {"step_us_median", bp.median},
            {"step_us_p90", bp.p90},
            {"step_us_p99", bp.p99},
            {"server_cpu_percent", 100.0 * big_cpu / big_s},
            {"clients_cpu_percent", 100.0 * client_cpu / big_s},
            {"seconds", big_s}});
    }
  } catch (const std::exception& e) {
    std::cerr << "skylane-bench-net: " << e.what() << "\n";
    rc = 1;
  }
  if (!jsonl.empty()) {
    std::ofstream out(jsonl, std::ios::app);
    for (const auto& f : figures) out << f.dump() << "\n";
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return rc;
}
