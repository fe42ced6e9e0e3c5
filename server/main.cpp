// skylane-server: the daemon that hosts rooms (worlds) and runs their lockstep over TCP.
#include <google/protobuf/stubs/logging.h>  // protobuf's SetLogHandler (its header lives in stubs/)
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <boost/asio.hpp>
#include <cstdint>
#include <functional>
#include <iostream>
#include <optional>
#include <utility>
#include <vector>

#include "server/event_loop.h"
#include "server/server.h"

namespace {

// protobuf logs one line per bad input (e.g. a string field that is not UTF-8): a hostile
// client could fill the log. The first 10 lines are kept, then every 1000th.
void RateLimitedProtobufLog(google::protobuf::LogLevel level, const char* file, int line,
                            const std::string& message) {
  static std::atomic<uint64_t> count{0};
  const uint64_t n = ++count;
  if (n > 10 && n % 1000 != 0) return;
  spdlog::warn("protobuf{}: {}{}", level >= google::protobuf::LOGLEVEL_ERROR ? " error" : "",
               message, n > 10 ? " (" + std::to_string(n) + " protobuf messages so far)" : "");
}

}  // namespace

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
  int64_t io_threads = -1;
  // Limits without a dedicated variable: set when given, else the config file's or the default.
  std::vector<std::pair<std::string, std::optional<uint64_t>>> limit_flags;
  auto limit = [&](const std::string& flag, uint64_t def, const std::string& what) {
    limit_flags.emplace_back(flag, std::nullopt);
    const std::size_t i = limit_flags.size() - 1;
    app.add_option_function<uint64_t>(
        "--" + flag, [&limit_flags, i](const uint64_t& v) { limit_flags[i].second = v; },
        what + " (default " + std::to_string(def) + ")");
  };
  std::string log_level = "info";
  app.add_option("-c,--config", config_path,
                 "JSON config file: host, port, maps_dir, limits{...: every limit flag below, "
                 "with '_' for '-'}, rooms[{name, map, "
                 "num_drones, seed, vanish_at_goal, on_collision, max_steps, step_timeout_ms, "
                 "max_episodes}] (flags override it)");
  app.add_option("--host", host, "address to bind (default 127.0.0.1, loopback only)");
  app.add_option("-p,--port", port, "TCP port (default 7415; 0 = pick a free one and print it)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--maps-dir", maps_dir,
                 "directory of map files (default: the shipped maps, " + defaults.maps_dir +
                     "); clients name a map only by its plain name in this folder, config "
                     "files may give paths");
  app.add_option("--max-frame-size", max_frame_size,
                 "largest frame payload accepted, bytes (default 16777216)");
  app.add_option("--max-connections", max_connections, "connection limit (default 64)");
  app.add_option("--max-rooms", max_rooms, "room limit (default 32)");
  app.add_option("--step-timeout-ms", step_timeout_ms,
                 "default step timeout of rooms: missing drones wait (default 2000)");
  limit("handshake-timeout-ms", defaults.handshake_timeout_ms, "a client must send Hello within");
  limit("idle-timeout-ms", defaults.idle_timeout_ms,
        "close a client that sent nothing this long while in no room or in a room with no "
        "episode running (0 = never)");
  limit("frame-timeout-ms", defaults.frame_timeout_ms,
        "a frame must be complete this long after its first byte, plus its length at "
        "--min-frame-bytes-per-s (0 = no deadline)");
  limit("min-frame-bytes-per-s", defaults.min_frame_bytes_per_s,
        "the slowest rate a large frame may arrive at");
  limit("max-buffered-bytes", defaults.max_buffered_bytes,
        "partly received frames of all connections together; the connection that exceeds it is "
        "closed");
  limit("max-queued-bytes", defaults.max_queued_bytes,
        "outgoing queue of an observer or learner that does not read (then SLOW_CONSUMER)");
  limit("drone-max-queued-bytes", defaults.drone_max_queued_bytes,
        "outgoing queue of a drone client that does not read (then SLOW_CONSUMER)");
  limit("max-bad-frames", defaults.max_bad_frames, "invalid messages tolerated per connection");
  limit("max-drones-per-room", defaults.max_drones_per_room, "drones a room may have");
  limit("max-rooms-per-client", defaults.max_rooms_per_client,
        "open rooms one client may have created");
  limit("room-idle-close-ms", defaults.room_idle_close_ms,
        "a client's room with no member is closed after this (at once when its creator left)");
  limit("evict-after-timeouts", defaults.evict_after_timeouts,
        "consecutive step timeouts after which a client's drones are released (0 = never)");
  limit("max-policy-bytes", defaults.max_policy_bytes,
        "largest PolicyUpdate payload relayed (only learners may send one)");
  limit("max-map-file-bytes", defaults.max_map_file_bytes,
        "a map file a client names is refused above this size");
  app.add_option("--busy-poll-us", busy_poll_us,
                 "keep polling this long after each event before sleeping: lower step latency, "
                 "one busy core while a room steps (default 0 = never)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--io-threads", io_threads,
                 "threads running the event loop; each room runs on a strand of its own, so rooms "
                 "step at once on different cores while one room's steps stay in order (0 = the "
                 "core count; default 0, here " +
                     std::to_string(skylane::server::IoThreads(0)) +
                     "; 1 = the single loop of earlier versions; busy polling polls on each)")
      ->check(CLI::Range(0, 256));
  int http_port = -2;
  std::string http_host, viewer_dir, replay_dir;
  uint64_t http_max_connections = 0, viewer_max_queued_bytes = 0, http_max_request_bytes = 0,
           max_replay_bytes = 0;
  int64_t http_idle_timeout_ms = -1;
  app.add_option(
         "--http-port", http_port,
         "serve the browser viewer, GET /rooms and each room's WebSocket stream (/ws?room=) "
         "on this port (0 = pick a free one and print it; default: no HTTP)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--http-host", http_host, "address of the HTTP endpoint (default 127.0.0.1)");
  app.add_option("--viewer-dir", viewer_dir,
                 "folder of the viewer page (index.html, viewer.js; default " +
                     defaults.http.viewer_dir + ")");
  app.add_option("--replay-dir", replay_dir,
                 "serve replay files of this folder by plain name: GET /replays, "
                 "/replay?path=NAME (default: none)");
  app.add_option("--http-max-connections", http_max_connections,
                 "HTTP and WebSocket connections (default 32)");
  app.add_option("--viewer-max-queued-bytes", viewer_max_queued_bytes,
                 "unsent bytes of a WebSocket viewer before it is dropped (default 8388608)");
  app.add_option("--http-max-request-bytes", http_max_request_bytes,
                 "largest HTTP request head or body, and WebSocket message in (default 16384)");
  app.add_option("--http-idle-timeout-ms", http_idle_timeout_ms,
                 "close an idle HTTP connection; ping a WebSocket viewer and close it when it does "
                 "not answer (default 30000; 0 = never)");
  app.add_option("--max-replay-bytes", max_replay_bytes,
                 "a larger replay file is not served (default 67108864)");
  int metrics_port = -2;
  std::string metrics_host;
  int64_t drain_seconds = -1;
  app.add_option("--metrics-port", metrics_port,
                 "serve only /healthz, /readyz and /metrics (Prometheus text format) on this port "
                 "(0 = pick a free one and print it; default: none; the --http-port serves them "
                 "too)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--metrics-host", metrics_host,
                 "address of the metrics endpoint (default 127.0.0.1)");
  app.add_option("--drain-seconds", drain_seconds,
                 "on SIGTERM: stop taking rooms and joins, let running episodes finish for up to "
                 "this long, say goodbye, exit 0; a second SIGTERM exits at once (default " +
                     std::to_string(defaults.drain_seconds) + "; 0 = no drain)")
      ->check(CLI::Range(0, 86400));
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error (default info)");
  CLI11_PARSE(app, argc, argv);

  // Logs go to stderr; stdout carries only the "listening on HOST:PORT" line.
  spdlog::set_default_logger(spdlog::stderr_color_mt("skylane-server"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  google::protobuf::SetLogHandler(&RateLimitedProtobufLog);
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
    if (io_threads >= 0) config.io_threads = static_cast<uint32_t>(io_threads);
    if (config.io_threads > 256) {
      throw std::runtime_error("io_threads: " + std::to_string(config.io_threads) +
                               " is more than 256");
    }
    for (const auto& [flag, value] : limit_flags) {
      if (!value) continue;
      const uint64_t v = *value;
      auto u32 = [&](uint32_t& out) {
        if (v > UINT32_MAX)
          throw std::runtime_error("--" + flag + ": " + std::to_string(v) + " is too large");
        out = static_cast<uint32_t>(v);
      };
      if (flag == "handshake-timeout-ms")
        u32(config.handshake_timeout_ms);
      else if (flag == "idle-timeout-ms")
        u32(config.idle_timeout_ms);
      else if (flag == "frame-timeout-ms")
        u32(config.frame_timeout_ms);
      else if (flag == "min-frame-bytes-per-s")
        u32(config.min_frame_bytes_per_s);
      else if (flag == "max-buffered-bytes")
        config.max_buffered_bytes = v;
      else if (flag == "max-queued-bytes")
        config.max_queued_bytes = v;
      else if (flag == "drone-max-queued-bytes")
        config.drone_max_queued_bytes = v;
      else if (flag == "max-bad-frames")
        u32(config.max_bad_frames);
      else if (flag == "max-drones-per-room")
        u32(config.max_drones_per_room);
      else if (flag == "max-rooms-per-client")
        u32(config.max_rooms_per_client);
      else if (flag == "room-idle-close-ms")
        u32(config.room_idle_close_ms);
      else if (flag == "evict-after-timeouts")
        u32(config.evict_after_timeouts);
      else if (flag == "max-policy-bytes")
        config.max_policy_bytes = v;
      else if (flag == "max-map-file-bytes")
        config.max_map_file_bytes = v;
    }
    if (http_port >= 0) config.http.port = http_port;
    if (!http_host.empty()) config.http.host = http_host;
    if (!viewer_dir.empty()) config.http.viewer_dir = viewer_dir;
    if (!replay_dir.empty()) config.http.replay_dir = replay_dir;
    if (http_max_connections)
      config.http.max_connections = static_cast<uint32_t>(http_max_connections);
    if (viewer_max_queued_bytes) config.http.viewer_max_queued_bytes = viewer_max_queued_bytes;
    if (http_max_request_bytes)
      config.http.max_request_bytes = static_cast<uint32_t>(http_max_request_bytes);
    if (http_idle_timeout_ms >= 0)
      config.http.idle_timeout_ms = static_cast<uint32_t>(http_idle_timeout_ms);
    if (max_replay_bytes) config.http.max_replay_bytes = max_replay_bytes;
    if (metrics_port >= 0) config.metrics.port = metrics_port;
    if (!metrics_host.empty()) config.metrics.host = metrics_host;
    if (drain_seconds >= 0) config.drain_seconds = static_cast<uint32_t>(drain_seconds);
    if (config.min_frame_bytes_per_s == 0) {
      throw std::runtime_error("--min-frame-bytes-per-s: must be > 0");
    }

    const unsigned threads = skylane::server::IoThreads(config.io_threads);
    skylane::server::IoPool pool(threads);
    boost::asio::io_context& io = pool.main();
    skylane::server::Server server(io, config, pool.contexts());
    const uint16_t bound = server.Listen();
    std::cout << "skylane-server listening on " << config.host << ":" << bound << std::endl;
    if (server.http_port() != 0) {
      std::cout << "skylane-server viewer at http://" << config.http.host << ":"
                << server.http_port() << "/" << std::endl;
    }
    if (server.metrics_port() != 0) {
      std::cout << "skylane-server metrics at http://" << config.metrics.host << ":"
                << server.metrics_port() << "/metrics" << std::endl;
    }
    // SIGTERM drains (docs/OPERATIONS.md); SIGINT says goodbye at once. A second signal while
    // draining exits at once (status 1), cutting the episodes still running.
    boost::asio::signal_set signals(server.lobby(), SIGINT, SIGTERM);  // handled on the lobby
    bool forced = false;
    std::function<void(const boost::system::error_code&, int)> on_signal =
        [&](const boost::system::error_code& ec, int sig) {
          if (ec) return;
          const char* name = sig == SIGINT ? "SIGINT" : "SIGTERM";
          if (server.draining() || server.shutting_down()) {
            spdlog::warn("second signal ({}): exiting at once", name);
            forced = true;
            server.Shutdown(std::string(name) + " (second signal)");
            pool.Stop();
            return;
          }
          if (sig == SIGTERM) {
            server.Drain(name, std::chrono::seconds(config.drain_seconds));
          } else {
            server.Shutdown(name);
          }
          if (!server.shutting_down()) signals.async_wait(on_signal);
        };
    signals.async_wait(on_signal);
    server.OnShutdown([&] {
      boost::system::error_code ignored;
      if (!forced) signals.cancel(ignored);
    });
    if (config.busy_poll_us > 0)
      spdlog::info("busy polling {} us after each event", config.busy_poll_us);
    spdlog::info("{} I/O thread(s)", threads);
    pool.Run(std::chrono::microseconds(config.busy_poll_us));
    spdlog::info("stopped");
    return forced ? 1 : 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    std::cerr << "skylane-server: " << e.what() << "\n";
    return 1;
  }
}
