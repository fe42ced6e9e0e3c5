// skylane-learner: trains MARL-SA (or a baseline) on a map, in process (--local) or against
// skylane-server, and writes learning curves, checkpoints, weights and summary.json to --out.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/core/task.h"
#include "common/learn/dqn_policy.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/solver/optimal_solver.h"
#include "common/train/marl_sa.h"
#ifdef SKYLANE_HAVE_CLIENT
#include "network_environment.h"
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace skylane {
namespace {

struct OptimalEval {
  std::vector<int> cost;  // -1 when not solved
  double median_ms = 0.0;
  int solved = 0;
};

// Optimal team costs of the evaluation tasks, cached in DIR/optimal_<key>.json.
OptimalEval SolveOptimal(const std::shared_ptr<const ShortestPaths>& paths,
                         const std::vector<Task>& tasks, const WorldConfig& world,
                         const fs::path& cache_file, double time_limit_ms) {
  OptimalEval out;
  if (fs::exists(cache_file)) {
    try {
      std::ifstream in(cache_file);
      const json j = json::parse(in);
      if (j.at("episodes").get<size_t>() == tasks.size()) {
        out.cost = j.at("cost").get<std::vector<int>>();
        out.median_ms = j.at("median_ms");
        for (int c : out.cost) out.solved += c >= 0;
        return out;
      }
    } catch (const std::exception& e) {
      spdlog::warn("{}: ignoring unreadable cache ({})", cache_file.string(), e.what());
    }
  }
  SolverOptions so;
  so.vanish_at_goal = world.vanish_at_goal;
  so.time_limit_ms = time_limit_ms;
  OptimalSolver solver(paths, so);
  std::vector<double> ms;
  auto t0 = std::chrono::steady_clock::now();
  for (size_t k = 0; k < tasks.size(); ++k) {
    const SolveResult r = solver.Solve(tasks[k]);
    out.cost.push_back(r.solved() ? r.cost : -1);
    out.solved += r.solved();
    ms.push_back(r.ms);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (k % 200 == 199)
      spdlog::info("optimal solver: {}/{} tasks, {:.1f}s", k + 1, tasks.size(), el);
  }
  std::sort(ms.begin(), ms.end());
  out.median_ms = ms.empty() ? 0.0 : ms[ms.size() / 2];
  json j{{"episodes", tasks.size()}, {"cost", out.cost}, {"median_ms", out.median_ms}};
  WriteFileAtomically(cache_file.string(), j.dump());
  return out;
}

std::string FormatDuration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  const int t = static_cast<int>(s + 0.5);
  std::ostringstream o;
  if (t >= 3600) o << t / 3600 << "h";
  if (t >= 60) o << (t / 60) % 60 << "m";
  o << t % 60 << "s";
  return o.str();
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int Main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("skylane-learner"));
  CLI::App app{"skylane-learner: MARL-SA training (paper §4.3) and its baselines"};

  std::string map_arg = "near-grid9", out_dir = "learner-out", methods_arg = "marl-sa";
  TrainerConfig tc;
  int eval_episodes = 1000, max_steps = 0;
  uint64_t eval_seed = 0;
  int64_t checkpoint_every = 1000;
  bool local = false, resume = false, paper = false, no_target = false, no_optimal = false;
  std::string mask = "unblocked", search_rule = "improved", server = "127.0.0.1:7415",
              room = "default";
  std::vector<int> hidden;
  double lr = 1e-3, solver_ms = 5000;
  tc.dqn = DqnConfig::Default(0);
  tc.dqn.hidden.clear();  // filled with |V| by the trainer unless --hidden
  tc.dqn.input_skip = 3.0;
  tc.dqn.output_init_scale = 0.1;
  tc.dqn.gamma = 0.99;

  app.add_option("--map", map_arg, "Map file, or a shipped map name (near-grid9, aoba18, ...)");
  app.add_option("--drones", tc.drones, "Drones per episode (paper: 3)")
      ->check(CLI::PositiveNumber);
  app.add_option("--rounds", tc.rounds, "MARL-SA rounds (paper: 3)")->check(CLI::PositiveNumber);
  tc.episodes_per_round = 30000;
  app.add_option("--episodes-per-round", tc.episodes_per_round,
                 "Training episodes per round (paper: 30000)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", tc.seed, "Seed: training task k is (seed, k); networks from it too");
  app.add_option("--method", methods_arg,
                 "marl-sa | independent | shared | search, or a comma list, or 'all'");
  app.add_flag("--local", local, "Run the world in process (otherwise connect to skylane-server)");
  app.add_option("--server", server, "skylane-server address HOST:PORT (networked mode)");
  app.add_option("--room", room, "Room on the server (networked mode)");
  app.add_option("--out", out_dir, "Output folder: METHOD.csv, METHOD.weights, summary.json");
  app.add_option("--eval-episodes", eval_episodes, "Greedy evaluation episodes (held back)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--eval-seed", eval_seed,
                 "Seed of the evaluation tasks (0 = derived from --seed)");
  app.add_option("--checkpoint-every", checkpoint_every,
                 "Checkpoint every N episodes (0 = rounds only)");
  app.add_flag("--resume", resume, "Continue from OUT/METHOD.ckpt when it exists");
  app.add_flag(
      "--paper", paper,
      "The paper's DQN variant: γ=0.9 per transition, no target network, no masking, no hint or "
      "skip, plain team reward");
  app.add_option("--hidden", hidden, "Hidden layer sizes (default: one layer of |V|)");
  app.add_option("--lr", lr, "Adam learning rate");
  app.add_option("--gamma", tc.dqn.gamma, "Discount per step (paper: 0.9 per transition)");
  app.add_option("--batch", tc.dqn.batch_size, "Minibatch size")->check(CLI::PositiveNumber);
  app.add_option("--replay", tc.dqn.replay_capacity, "Replay memory capacity")
      ->check(CLI::PositiveNumber);
  app.add_option("--learn-starts", tc.dqn.learn_starts, "Transitions before the first update");
  app.add_option("--target-sync", tc.dqn.target_sync, "Updates between target-network syncs");
  app.add_flag("--no-target", no_target, "No target network (bootstrap from the online net)");
  app.add_flag("--double", tc.dqn.double_dqn, "Double DQN");
  app.add_option("--mask", mask, "Action mask: none | neighbors | unblocked");
  bool no_hint = false, skip_in_q = false;
  app.add_flag("--skip-in-q", skip_in_q,
               "The skip is part of Q (learning unlearns it) instead of a policy bias only");
  app.add_flag("--no-search-hint", no_hint, "τ without the search module's decision block");
  app.add_option(
      "--input-skip", tc.dqn.input_skip,
      "Q = MLP + s*hint (or s*(coll(V)+1) without the hint): start at the search module");
  app.add_option("--reward-scale", tc.reward_scale, "Learning reward scale (0 = automatic)");
  app.add_option("--collision-penalty", tc.collision_penalty, "Extra cost per collision");
  bool per_decision = false;
  app.add_flag("--discount-per-decision", per_decision,
               "Discount gamma per decision (default: gamma^k over a k-step transition)");
  app.add_option("--eps-start", tc.eps_start_first, "Initial epsilon of MARL-SA round 1");
  app.add_option("--eps-baselines", tc.eps_start_baselines,
                 "Initial epsilon of independent/shared");
  app.add_flag("--baseline-skip", tc.baseline_skip, "Give independent/shared the skip prior too");
  app.add_option("--eps-later", tc.eps_start_later, "Initial epsilon of rounds 2..");
  app.add_option("--eps-end", tc.eps_end, "Final epsilon");
  app.add_option("--eps-decay", tc.eps_decay_fraction,
                 "Fraction of a round over which epsilon decays");
  app.add_option("--updates-per-transition", tc.updates_per_transition,
                 "Minibatch updates per transition");
  app.add_flag("--shield", tc.shield,
               "Frozen DQN copies (and the evaluation) leave the search module's choice only "
               "where no other drone is at, flying to, or predicted to enter that node");
  app.add_option("--train-every", tc.train_every,
                 "Run the updates after every K-th transition of a network (DQN's update "
                 "frequency; 1 = every transition)")
      ->check(CLI::PositiveNumber);
  app.add_option("--baseline-train-every", tc.baseline_train_every,
                 "The same for independent/shared (0 = --train-every)")
      ->check(CLI::NonNegativeNumber);
  double train_steps_scale = 1.0;
  app.add_option("--train-max-steps-scale", train_steps_scale,
                 "Training episodes stop at this fraction of the step limit (evaluation: the full "
                 "limit); < 1 speeds up untrained baselines that fly until the limit");
  app.add_option("--max-steps", max_steps, "Episode step limit (0 = DefaultMaxSteps of the map)");
  app.add_option("--search-rule", search_rule, "Search module rule: improved | paper");
  app.add_flag("--no-optimal", no_optimal, "Skip the optimal solver (no cost_ratio)");
  app.add_option("--solver-time-ms", solver_ms, "Optimal solver time limit per task");
  CLI11_PARSE(app, argc, argv);

  tc.mask = ParseActionMask(mask);
  if (per_decision) tc.discount_per_step = false;
  if (no_hint) tc.search_hint = false;
  tc.dqn.skip_in_q = skip_in_q;
  tc.search.rule = ParseSearchRule(search_rule);
  tc.dqn.adam.learning_rate = lr;
  if (!hidden.empty()) tc.dqn.hidden = hidden;
  if (no_target) tc.dqn.target_network = false;
  if (paper) {
    tc.mask = ActionMask::kNone;
    tc.dqn.target_network = false;
    tc.dqn.double_dqn = false;
    tc.dqn.input_skip = 0.0;
    tc.dqn.output_init_scale = 1.0;
    tc.search_hint = false;
    tc.collision_penalty = 0.0;
    tc.reward_scale = 1.0;
    tc.discount_per_step = false;
    tc.dqn.gamma = 0.9;
    tc.eps_start_first = 1.0;
    tc.eps_start_later = 0.2;
  }

  Map map;
#ifdef SKYLANE_HAVE_CLIENT
  std::unique_ptr<client::Client> net_client;
  std::unique_ptr<NetworkEnvironment> net_env;
#endif
  if (local) {
    map = LoadMap(ResolveMapPath(map_arg));
  } else {
#ifdef SKYLANE_HAVE_CLIENT
    const auto colon = server.rfind(':');
    if (colon == std::string::npos) throw std::invalid_argument("--server must be HOST:PORT");
    client::ClientOptions co;
    co.name = "skylane-learner";
    co.role = wire::ROLE_LEARNER;
    net_client = std::make_unique<client::Client>(co);
    net_client->Connect(server.substr(0, colon),
                        static_cast<uint16_t>(std::stoi(server.substr(colon + 1))));
    const client::RoomHandle rh = net_client->Join(room);
    net_client->ClaimIds({0});
    const wire::RoomConfig& rc = rh.info.config();
    map.name = rc.map();
    map.graph = rh.graph;
    tc.drones = rc.num_drones();
    if (rc.seed() != tc.seed) {
      spdlog::info("using the room's seed {} (not --seed {})", rc.seed(), tc.seed);
      tc.seed = rc.seed();
    }
    tc.world.vanish_at_goal = rc.vanish_at_goal();
    if (rc.max_steps() > 0) max_steps = rc.max_steps();
    spdlog::info("networked: room {} on {} ({} drones), flying drone 0 from {}", room, map.name,
                 tc.drones, server);
    net_env = std::make_unique<NetworkEnvironment>(net_client.get(), 0);
#else
    spdlog::error("this skylane-learner was built without the client library: use --local");
    return 2;
#endif
  }
  auto paths = std::make_shared<const ShortestPaths>(map.graph);
  tc.world.max_steps = max_steps > 0 ? max_steps : DefaultMaxSteps(*paths);
  tc.search.vanish_at_goal = tc.world.vanish_at_goal;
  const WorldConfig eval_world = tc.world;  // evaluation always uses the full step limit
  if (local && train_steps_scale > 0 && train_steps_scale < 1) {
    tc.world.max_steps =
        std::max(10, static_cast<int>(std::lround(train_steps_scale * tc.world.max_steps)));
  }
  fs::create_directories(out_dir);
  const fs::path out(out_dir);

  std::vector<std::string> methods;
  if (methods_arg == "all") {
    methods = {"search", "marl-sa", "independent", "shared"};
  } else {
    std::stringstream ss(methods_arg);
    for (std::string m; std::getline(ss, m, ',');) methods.push_back(m);
  }
  for (const auto& m : methods) {
    ParseTrainMethod(m);  // validate early
    if (!local && m != "marl-sa") {
      throw std::invalid_argument("networked mode trains --method marl-sa only (got " + m + ")");
    }
  }

  // Held-back evaluation tasks (a different stream from the training tasks).
  if (eval_seed == 0) eval_seed = MixSeed(tc.seed, 0x6576616c);
  std::vector<Task> eval_tasks;
  for (int k = 0; k < eval_episodes; ++k) {
    eval_tasks.push_back(GenerateTask(map.graph->NumNodes(), tc.drones, eval_seed, k));
  }
  OptimalEval optimal;
  if (!no_optimal && eval_episodes > 0) {
    const fs::path cache =
        out / ("optimal_" + std::to_string(tc.drones) + "d_" + std::to_string(eval_seed) + ".json");
    optimal = SolveOptimal(paths, eval_tasks, tc.world, cache, solver_ms);
    spdlog::info("optimal solver: {}/{} evaluation tasks solved, median {:.2f} ms", optimal.solved,
                 eval_tasks.size(), optimal.median_ms);
  }

  const fs::path summary_path = out / "summary.json";
  json summary = json::object();
  if (fs::exists(summary_path)) {
    try {
      summary = json::parse(ReadText(summary_path));
    } catch (...) {
      summary = json::object();
    }
  }
  summary["map"] = map.name;
  summary["map_nodes"] = map.graph->NumNodes();
  summary["drones"] = tc.drones;
  summary["seed"] = tc.seed;
  summary["eval_seed"] = eval_seed;
  summary["eval_episodes"] = eval_episodes;
  if (!optimal.cost.empty()) {
    long long sum = 0;
    for (int c : optimal.cost) sum += c >= 0 ? c : 0;
    summary["optimal"] = {{"solved", optimal.solved},
                          {"mean_team_cost", optimal.solved ? double(sum) / optimal.solved : 0.0},
                          {"median_ms", optimal.median_ms}};
  }

  for (const std::string& mname : methods) {
    TrainerConfig cfg = tc;
    cfg.method = ParseTrainMethod(mname);
    std::unique_ptr<LocalEnvironment> local_env;
    TrainingEnvironment* env = nullptr;
    if (local) {
      local_env = std::make_unique<LocalEnvironment>(paths, cfg.world, cfg.search);
      env = local_env.get();
    }
#ifdef SKYLANE_HAVE_CLIENT
    if (!local) env = net_env.get();
#endif
    Trainer trainer(paths, cfg, env);
    const fs::path csv_path = out / (mname + ".csv");
    const fs::path ckpt_path = out / (mname + ".ckpt");
    std::vector<std::string> kept_rows;
    if (resume && fs::exists(ckpt_path)) {
      trainer.RestoreState(ReadWeightsFile(ckpt_path.string()));
      std::ifstream in(csv_path);
      std::string line;
      std::getline(in, line);  // header
      while (static_cast<int64_t>(kept_rows.size()) < trainer.episode() && std::getline(in, line)) {
        kept_rows.push_back(line);
      }
      spdlog::info("{}: resumed at episode {}", mname, trainer.episode());
    }
    std::ofstream csv(csv_path, std::ios::trunc);
    csv << EpisodeCsvHeader() << '\n';
    for (const auto& r : kept_rows) csv << r << '\n';

    const auto t0 = std::chrono::steady_clock::now();
    const int64_t start_ep = trainer.episode();
    auto last_print = t0;
    int window_n = 0, window_arrived = 0, window_drones = 0, window_cost_n = 0;
    double window_cost = 0;
    auto on_episode = [&](const EpisodeRecord& r) {
      csv << EpisodeCsvRow(r) << '\n';
      ++window_n;
      window_arrived += r.arrived;
      window_drones += r.drones;
      if (r.arrived == r.drones) window_cost += r.team_cost, ++window_cost_n;
      const auto now = std::chrono::steady_clock::now();
      const bool last = r.episode + 1 == trainer.total_episodes();
      if (std::chrono::duration<double>(now - last_print).count() >= 2.0 || last) {
        const double el = std::chrono::duration<double>(now - t0).count();
        const double done = static_cast<double>(r.episode + 1 - start_ep);
        const double eta = el / std::max(1.0, done) * (trainer.total_episodes() - r.episode - 1);
        spdlog::info(
            "{} round {}/{} episode {}/{} goal {:.3f} cost {:.1f} eps {:.3f} loss {:.4f} "
            "{:.0f} ep/s ETA {}",
            mname, r.round, cfg.rounds, r.episode + 1, trainer.total_episodes(),
            window_drones ? double(window_arrived) / window_drones : 0.0,
            window_cost_n ? window_cost / window_cost_n : 0.0, r.epsilon, r.loss,
            done / std::max(el, 1e-9), FormatDuration(eta));
        window_n = window_arrived = window_drones = window_cost_n = 0;
        window_cost = 0;
        last_print = now;
      }
    };
    auto checkpoint = [&](const std::string& bytes) {
      csv.flush();
      WriteFileAtomically(ckpt_path.string(), bytes);
    };
    trainer.Run(on_episode, checkpoint, checkpoint_every);
    csv.close();
    const double train_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (int i = 0; i < trainer.num_learners(); ++i) {
      const std::string name = trainer.num_learners() == 1
                                   ? mname + ".weights"
                                   : mname + "_drone" + std::to_string(i) + ".weights";
      WriteFileAtomically((out / name).string(), trainer.WeightBytes(i));
    }

    // Greedy evaluation of the deployed configuration on the held-back tasks.
    auto owned = trainer.EvaluationPolicies(tc.drones);
    std::vector<Policy*> policies;
    for (auto& p : owned) policies.push_back(p.get());
    World world(map.graph, eval_world);
    MetricsAccumulator acc;
    long long both_m = 0, both_o = 0;
    int both = 0;
    for (size_t k = 0; k < eval_tasks.size(); ++k) {
      const EpisodeStats st = RunEpisode(world, eval_tasks[k], policies);
      acc.Add(st);
      if (!optimal.cost.empty() && st.AllArrived() && optimal.cost[k] >= 0) {
        both_m += st.team_cost;
        both_o += optimal.cost[k];
        ++both;
      }
    }
    const EvalMetrics m = acc.Summary();
    json entry{{"goal_rate", m.goal_rate},
               {"mean_team_cost", m.mean_team_cost},
               {"collision_rate", m.collision_rate},
               {"deadlock_rate", m.deadlock_rate},
               {"all_arrived_rate", m.episodes ? double(m.all_arrived_episodes) / m.episodes : 0.0},
               {"mean_steps", m.mean_steps},
               {"episodes", m.episodes},
               {"train_episodes", trainer.total_episodes()},
               {"rounds", cfg.rounds},
               {"episodes_per_round", cfg.episodes_per_round},
               {"train_seconds", train_s},
               {"paper_variant", paper}};
    if (both > 0) {
      entry["cost_ratio"] = double(both_m) / double(both_o);
      entry["mean_optimal_cost"] = double(both_o) / both;
      entry["compared_episodes"] = both;
    } else {
      entry["cost_ratio"] = nullptr;
    }
    if (trainer.num_learners() > 0) entry["updates"] = trainer.learner(0).updates();
    summary["methods"][mname] = entry;
    WriteFileAtomically(summary_path.string(), summary.dump(2) + "\n");
    spdlog::info(
        "{}: greedy eval on {} tasks: goal {:.4f} cost {:.2f} ratio {} collisions {:.4f} "
        "deadlocks {:.4f} ({} training)",
        mname, m.episodes, m.goal_rate, m.mean_team_cost,
        both > 0 ? std::to_string(double(both_m) / double(both_o)) : "n/a", m.collision_rate,
        m.deadlock_rate, FormatDuration(train_s));
  }
  std::cout << summary.dump() << std::endl;
#ifdef SKYLANE_HAVE_CLIENT
  if (net_client) {
    int accepted = 0;
    for (const auto& r : net_env->reports()) accepted += r.accepted();
    spdlog::info("networked: {} policy reports ({} accepted)", net_env->reports().size(), accepted);
    net_client->Goodbye("training done");
  }
#endif
  return 0;
}

}  // namespace
}  // namespace skylane

int main(int argc, char** argv) {
  try {
    return skylane::Main(argc, argv);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
