// skylane-drone: flies one or more drones of a server room with the search module (or a policy
// relayed by a learner) across episodes until the room closes, the server says goodbye, or
// SIGINT/SIGTERM.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <map>
#include <thread>

#include "client/client.h"
#include "client/policy_guard.h"
#include "common/learn/dqn.h"
#include "common/learn/dqn_format.h"
#include "common/learn/dqn_weights.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy_registry.h"
#include "common/policy/search_policy.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  namespace sc = skylane::client;
  CLI::App app{
      "skylane-drone: connects to a skylane-server, joins a room, claims drones and flies them "
      "with the search module across episodes until the room closes or it is stopped. Accepts "
      "relayed policy updates (formats: see --list-formats) and reports the version it holds."};
  std::string host = "127.0.0.1";
  int port = 7415;
  std::string room_name = "default";
  std::string name = "skylane-drone";
  int count = 1;
  std::vector<int> ids;
  std::string rule = skylane::kDefaultSearchRuleName;
  uint64_t max_episodes = 0;
  std::string log_level = "info";
  bool list_formats = false;
  std::string weights_path;
  double wait = 10.0;
  int busy_poll_us = 0;
  uint64_t max_policy_bytes = sc::kDefaultMaxPolicyBytes;
  app.add_option("--host", host, "server address (default 127.0.0.1)");
  app.add_option("-p,--port", port, "server port (default 7415)")->check(CLI::Range(1, 65535));
  app.add_option("-r,--room", room_name, "room to join (default 'default')");
  app.add_option("-n,--drones", count, "how many free drones to claim (default 1)")
      ->check(CLI::PositiveNumber);
  app.add_option("--drone-ids", ids, "claim exactly these drone indices (overrides --drones)");
  app.add_option("--name", name, "client name shown in the server log");
  app.add_option("--search-rule", rule,
                 "search module rule: fleet (default), improved or paper (docs/SEARCH.md)")
      ->check(CLI::IsMember({"fleet", "improved", "paper"}));
  app.add_option("--episodes", max_episodes,
                 "leave after this many finished episodes (default 0: until the room closes)");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error (default info)");
  app.add_option("--weights", weights_path,
                 "start with a frozen DQN from this weights file (format skylane.dqn.v1, as "
                 "written by skylane-learner) instead of the search module");
  app.add_option("--wait", wait,
                 "seconds to keep retrying while the server is unreachable or the room does not "
                 "exist yet (default 10)");
  app.add_option("--busy-poll-us", busy_poll_us,
                 "keep reading this long before sleeping on the socket: lower step latency, one "
                 "busy core while the room steps (default 0 = never)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--max-policy-bytes", max_policy_bytes,
                 "refuse relayed policy updates larger than this (default 16777216); DQN updates "
                 "whose layer sizes do not match their length are refused before any allocation");
  app.add_flag("--list-formats", list_formats, "print the policy formats it accepts and exit");
  CLI11_PARSE(app, argc, argv);

  spdlog::set_default_logger(spdlog::stderr_color_mt("skylane-drone"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [" + name + "] %v");
  skylane::PolicyRegistry registry;
  skylane::RegisterBuiltinPolicies(registry);
  if (list_formats) {
    for (const auto& f : registry.formats()) std::cout << f << "\n";
    return 0;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  try {
    sc::ClientOptions options;
    options.name = name;
    options.role = skylane::wire::ROLE_DRONE;
    options.should_stop = [] { return g_stop.load(); };
    options.busy_poll = std::chrono::microseconds(busy_poll_us);
    sc::Client client(options);
    // Retry while the server is not up yet or the room does not exist yet (a learner may
    // create it), for up to --wait seconds.
    const auto wait_until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait);
    const sc::RoomHandle room = [&] {
      while (true) {
        try {
          if (!client.connected()) client.Connect(host, static_cast<uint16_t>(port));
          return client.Join(room_name);
        } catch (const sc::ClientError& e) {
          const bool retry =
              e.kind() == sc::ErrorKind::kConnection ||
              (e.kind() == sc::ErrorKind::kServer && e.code() == skylane::wire::UNKNOWN_ROOM);
          if (!retry || std::chrono::steady_clock::now() >= wait_until || g_stop) throw;
          spdlog::debug("{}; retrying", e.what());
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
      }
    }();
    skylane::PolicyContext context{std::make_shared<skylane::ShortestPaths>(room.graph),
                                   room.info.config().vanish_at_goal(),
                                   room.info.config().num_drones()};
    std::string format = skylane::kSearchPolicyFormat;
    uint64_t version = 0;
    std::string policy_bytes = rule;
    if (!weights_path.empty()) {
      format = skylane::kDqnWeightsFormat;
      policy_bytes = skylane::ReadWeightsFile(weights_path);
      try {
        registry.Make(format, policy_bytes, context);  // fail now, naming the file, if bad
      } catch (const std::exception& e) {
        throw std::runtime_error(weights_path + ": " + e.what());
      }
    }
    std::map<skylane::DroneId, std::unique_ptr<skylane::Policy>> policies;
    auto policy_for = [&](skylane::DroneId d) -> skylane::Policy& {
      auto& p = policies[d];
      if (!p) p = registry.Make(format, policy_bytes, context);
      return *p;
    };

    uint64_t episodes = 0, steps = 0, arrived = 0, drones_total = 0, collisions = 0;
    const auto t0 = std::chrono::steady_clock::now();
    client.on_step_result = [&](const skylane::wire::StepResult&) { ++steps; };
    client.on_episode_end = [&](const skylane::wire::EpisodeEnd& e) {
      ++episodes;
      arrived += e.arrived();
      drones_total += e.num_drones();
      collisions += e.collisions();
      spdlog::debug("episode {}: {} steps, {}/{} arrived, cost {}", e.episode(), e.steps(),
                    e.arrived(), e.num_drones(), e.team_cost());
      if (max_episodes > 0 && episodes >= max_episodes) g_stop = true;
    };
    client.on_error = [&](const skylane::wire::Error& e) {
      spdlog::warn("server: {} {}", skylane::wire::ErrorCode_Name(e.code()), e.message());
    };
    client.on_policy_update = [&](const skylane::wire::PolicyUpdate& u) {
      if (const auto refused = sc::CheckPolicyUpdate(u.format(), u.data(), max_policy_bytes)) {
        spdlog::warn(
            "policy update from {} ({} version {}, {} bytes) refused: {}; keeping {} "
            "version {}",
            u.from(), u.format(), u.version(), u.data().size(), *refused, format, version);
        client.ReportPolicy(format, version, false, *refused);
        return;
      }
      try {
        std::map<skylane::DroneId, std::unique_ptr<skylane::Policy>> fresh;
        for (const auto& [d, p] : policies) fresh[d] = registry.Make(u.format(), u.data(), context);
        // Validate even when no drone has acted yet.
        if (fresh.empty()) registry.Make(u.format(), u.data(), context);
        policies = std::move(fresh);
        format = u.format();
        policy_bytes = u.data();
        version = u.version();
        spdlog::info("policy update from {}: now flying {} version {} ({} bytes)", u.from(), format,
                     version, u.data().size());
        client.ReportPolicy(format, version, true);
      } catch (const std::exception& e) {
        spdlog::warn("policy update from {} ({} version {}) rejected: {}; keeping {} version {}",
                     u.from(), u.format(), u.version(), e.what(), format, version);
        client.ReportPolicy(format, version, false, e.what());
      }
    };

    const auto claimed = ids.empty() ? client.Claim(count) : client.ClaimIds(ids);
    spdlog::info("joined room {} (map {}, {} drones), flying drone(s) {}", room.name(),
                 room.info.config().map(), room.info.config().num_drones(),
                 fmt::join(claimed, ","));
    while (auto obs = client.NextObservation()) {
      client.Act(*obs, policy_for(obs->drone).Act(obs->view()));
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "skylane-drone " << name << ": " << episodes << " episodes, " << steps
              << " steps in " << seconds << " s (" << (seconds > 0 ? steps / seconds : 0.0)
              << " steps/s), goal rate "
              << (drones_total ? static_cast<double>(arrived) / drones_total : 0.0) << ", "
              << collisions << " collisions, policy " << format << " v" << version << "; "
              << client.end_reason() << std::endl;
    client.Goodbye("done");
    return 0;
  } catch (const sc::ClientError& e) {
    spdlog::error("{} error: {}", sc::ToString(e.kind()), e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
