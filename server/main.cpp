// skylane-server: the daemon that hosts rooms (worlds) and runs their lockstep over TCP.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <boost/asio.hpp>
#include <iostream>
#include <utility>

#include "server/event_loop.h"
#include "server/server.h"

int main(int argc, char** argv) {
  using skylane::server::ServerConfig;
  CLI::App app{
      "skylane-server: hosts rooms (worlds on shipped maps) and runs their lockstep over TCP "
      "(length-prefixed protobuf, see docs/PROTOCOL.md). With no flags it serves one room "
      "'default' (near-grid9, 3 drones, seed 1) on 127.0.0.1:7415."};
  ServerConfig defaults;
  std::string config_path;
  std::string host;
  int port = -1;
  std::string maps_dir;
  uint32_t max_frame_size = 0, max_connections = 0, step_timeout_ms = 0, max_rooms = 0;
  int64_t busy_poll_us = -1;
  std::string log_level = "info";
  app.add_option("-c,--config", config_path,
                 "JSON config file: host, port, maps_dir, limits{...}, rooms[{name, map, "
                 "num_drones, seed, vanish_at_goal, on_collision, max_steps, step_timeout_ms, "
                 "max_episodes}] (flags override it)");
  app.add_option("--host", host, "address to bind (default 127.0.0.1, loopback only)");
  app.add_option("-p,--port", port, "TCP port (default 7415; 0 = pick a free one and print it)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--maps-dir", maps_dir,
                 "directory of map files (default: the shipped maps, " + defaults.maps_dir + ")");
  app.add_option("--max-frame-size", max_frame_size,
                 "largest frame payload accepted, bytes (default 16777216)");
  app.add_option("--max-connections", max_connections, "connection limit (default 64)");
  app.add_option("--max-rooms", max_rooms, "room limit (default 32)");
  app.add_option("--step-timeout-ms", step_timeout_ms,
                 "default step timeout of rooms: missing drones wait (default 2000)");
  app.add_option("--busy-poll-us", busy_poll_us,
                 "keep polling this long after each event before sleeping: lower step latency, "
                 "one busy core while a room steps (default 0 = never)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error (default info)");
  CLI11_PARSE(app, argc, argv);

  // Logs go to stderr; stdout carries only the "listening on HOST:PORT" line.
  spdlog::set_default_logger(spdlog::stderr_color_mt("skylane-server"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  try {
    ServerConfig config =
        config_path.empty() ? defaults : skylane::server::LoadServerConfig(config_path);
    if (!host.empty()) config.host = host;
    if (port >= 0) config.port = static_cast<uint16_t>(port);
    if (!maps_dir.empty()) config.maps_dir = maps_dir;
    if (max_frame_size) config.max_frame_size = max_frame_size;
    if (max_connections) config.max_connections = max_connections;
    if (max_rooms) config.max_rooms = max_rooms;
    if (step_timeout_ms) config.step_timeout_ms = step_timeout_ms;
    if (busy_poll_us >= 0) config.busy_poll_us = static_cast<uint32_t>(busy_poll_us);

    boost::asio::io_context io(1);  // one thread runs it
    skylane::server::Server server(io, config);
    const uint16_t bound = server.Listen();
    std::cout << "skylane-server listening on " << config.host << ":" << bound << std::endl;
    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](const boost::system::error_code& ec, int sig) {
      if (ec) return;
      server.Shutdown(sig == SIGINT ? "SIGINT" : "SIGTERM");
    });
    if (config.busy_poll_us > 0)
      spdlog::info("busy polling {} us after each event", config.busy_poll_us);
    skylane::server::RunEventLoop(io, std::chrono::microseconds(config.busy_poll_us));
    spdlog::info("stopped");
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    std::cerr << "skylane-server: " << e.what() << "\n";
    return 1;
  }
}
