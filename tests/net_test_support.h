// Helpers for the network tests: an in-process server on an ephemeral port and a good client.
#pragma once

#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "client/client.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/search_policy.h"
#include "net_io_threads.h"
#include "server/event_loop.h"
#include "server/server.h"

namespace skylane::nettest {

// A skylane server running its io_context on background threads (TestIoThreads(), or
// `io_threads` when > 0), on 127.0.0.1:<ephemeral>.
class TestServer {
 public:
  explicit TestServer(server::ServerConfig config, unsigned io_threads = 0) {
    config.host = "127.0.0.1";
    config.port = 0;
    pool_ = std::make_unique<server::IoPool>(io_threads > 0 ? io_threads : TestIoThreads());
    server_ = std::make_unique<server::Server>(pool_->main(), config, pool_->contexts());
    port_ = server_->Listen();
    const auto busy = std::chrono::microseconds(config.busy_poll_us);
    thread_ = std::thread([this, busy] { pool_->Run(busy); });
  }
  ~TestServer() {
    boost::asio::post(server_->lobby(), [this] { server_->Shutdown("test over"); });
    thread_.join();
  }
  uint16_t port() const { return port_; }

 private:
  std::unique_ptr<server::IoPool> pool_;
  std::unique_ptr<server::Server> server_;
  uint16_t port_ = 0;
  std::thread thread_;
};

inline server::RoomSpec Room(const std::string& name, int drones, uint32_t timeout_ms = 3000,
                             int max_steps = 60) {
  server::RoomSpec spec;
  spec.name = name;
  spec.map = "near-grid9";
  spec.num_drones = drones;
  spec.seed = 11;
  spec.max_steps = max_steps;
  spec.step_timeout_ms = timeout_ms;
  return spec;
}

inline server::ServerConfig Config(std::vector<server::RoomSpec> rooms) {
  server::ServerConfig config;
  config.rooms = std::move(rooms);
  config.handshake_timeout_ms = 3000;
  return config;
}

inline client::ClientOptions Options(const std::string& name, wire::Role role = wire::ROLE_DRONE) {
  client::ClientOptions o;
  o.name = name;
  o.role = role;
  o.reply_timeout = std::chrono::milliseconds(5000);
  return o;
}

// Flies the client's claimed drones with the search module until `episodes` episodes ended
// (not aborted). Returns how many ended.
inline int Fly(client::Client& c, const client::RoomHandle& room, int episodes) {
  SearchConfig sc;
  sc.vanish_at_goal = room.info.config().vanish_at_goal();
  SearchPolicy policy(std::make_shared<ShortestPaths>(room.graph), sc);
  int done = 0;
  c.on_episode_end = [&](const wire::EpisodeEnd& e) {
    if (!e.aborted()) ++done;
  };
  while (done < episodes) {
    auto obs = c.NextObservation();
    if (!obs) break;
    c.Act(*obs, policy.Act(obs->view()));
  }
  c.on_episode_end = nullptr;
  return done;
}

// A well-behaved client: joins `room`, claims `count` drones, flies `episodes` episodes.
inline int GoodClientFlies(uint16_t port, const std::string& room, int count, int episodes) {
  client::Client c(Options("good"));
  c.Connect("127.0.0.1", port);
  const auto handle = c.Join(room);
  c.Claim(count);
  const int done = Fly(c, handle, episodes);
  c.Goodbye();
  return done;
}

// Reads until an Error arrives (skipping other messages); nullopt when the connection closes or
// nothing arrives within the timeout.
inline std::optional<wire::Error> AwaitError(
    client::Client& c, std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  try {
    while (std::chrono::steady_clock::now() < deadline) {
      auto env = c.Receive(std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now()));
      if (!env) return std::nullopt;
      if (env->has_error()) return env->error();
    }
  } catch (const client::ClientError&) {
  }
  return std::nullopt;
}

// True when the server closes the connection within the timeout (reads and drops messages).
inline bool ClosedByServer(client::Client& c,
                           std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  try {
    while (std::chrono::steady_clock::now() < deadline) {
      c.Receive(std::chrono::milliseconds(100));
    }
  } catch (const client::ClientError& e) {
    return e.kind() == client::ErrorKind::kClosed || e.kind() == client::ErrorKind::kConnection;
  }
  return false;
}

}  // namespace skylane::nettest
