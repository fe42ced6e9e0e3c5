// skylane-learner: trains MARL-SA (or a baseline) on a map, in process (--local) or against
// skylane-server, and writes learning curves, checkpoints, weights and summary.json to --out.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/core/file_read.h"
#include "common/core/task.h"
#include "common/learn/dqn_metadata.h"
#include "common/learn/dqn_policy.h"
#include "common/learn/dqn_weights.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/policy/search_policy.h"
#include "common/solver/optimum_comparison.h"
#include "common/train/local_environment.h"
#include "common/train/trainer.h"
#include "drp_learner.h"
#include "learner_options.h"
#include "lifelong_baseline.h"
#include "lifelong_learner.h"
#include "lifelong_stopped.h"
#include "optimal_cache.h"
#include "progress_log.h"
#include "recording_environment.h"
#ifdef SKYLANE_HAVE_CLIENT
#include "network_environment.h"
#include "room_pool.h"
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace skylane::learner {
namespace {

// The signal (SIGTERM or SIGINT) that asked the learner to stop, 0 while none has. The trainer
// polls it before every episode, checkpoints and returns.
volatile std::sig_atomic_t g_stop_signal = 0;

void OnStopSignal(int signo) { g_stop_signal = signo; }

// Thrown out of a method's run once it has checkpointed after a stop signal.
struct Interrupted {
  int signo;
};

// The run's own files read back on --resume, through the one safe reader (a FIFO or device in
// the output folder is refused, not waited on or streamed).
constexpr uint64_t kMaxRunTextBytes = uint64_t{1} << 30;  // summary.json, METHOD.csv

std::string ReadText(const fs::path& p) {
  return ReadRegularFile(p.string(), kMaxRunTextBytes, "run file");
}

// What every method of one run shares: the map, the evaluation tasks and their optimum.
struct RunContext {
  const LearnerOptions* options = nullptr;
  Map map;
  std::shared_ptr<const ShortestPaths> paths;
  TrainerConfig trainer;   // with the map's step limit (training may stop earlier)
  WorldConfig eval_world;  // evaluation always uses the full step limit
  std::vector<Task> eval_tasks;
  OptimalEval optimal;
  fs::path out;
  TrainingEnvironment* network = nullptr;  // the networked environment, or null (local)
#ifdef SKYLANE_HAVE_CLIENT
  RoomPool* pool = nullptr;  // --rooms: the rooms (network is then its broadcast environment)
#endif
};

// Trains one method, writes its CSV, checkpoints and weights, evaluates it greedily on the
// held-back tasks and returns its summary entry.
json RunMethod(const RunContext& run, const std::string& mname) {
  const LearnerOptions& o = *run.options;
  TrainerConfig cfg = run.trainer;
  cfg.method = ParseTrainMethod(mname);
  std::unique_ptr<LocalEnvironment> local_env;
  TrainingEnvironment* env = run.network;
  if (o.local) {
    local_env = std::make_unique<LocalEnvironment>(run.paths, cfg.world, cfg.search);
    env = local_env.get();
  }
  std::unique_ptr<RecordingEnvironment> recorder;  // --record-every: wraps the local environment
  const fs::path replay_path = run.out / (mname + ".replay.jsonl");
  auto start_recording = [&](int64_t first_episode) {
    if (o.record_every <= 0) return;
    if (!local_env) throw std::invalid_argument("--record-every needs --local");
    ReplayHeader header;
    header.map = run.map.name;
    header.world = cfg.world;
    header.seed = cfg.seed;
    header.policy = mname + " (training)";
    header.version = SKYLANE_VERSION;
    header.graph = run.map.graph;
    recorder = std::make_unique<RecordingEnvironment>(*local_env, replay_path.string(), header,
                                                      o.record_every, first_episode);
    env = recorder.get();
  };
  start_recording(0);
  Trainer trainer(run.paths, cfg, env);
  const fs::path csv_path = run.out / (mname + ".csv");
  const fs::path ckpt_path = run.out / (mname + ".ckpt");
  std::vector<std::string> kept_rows;
  if (o.resume && fs::exists(ckpt_path)) {
    trainer.RestoreState(ReadWeightsFile(ckpt_path.string(), kMaxCheckpointFileBytes),
                         ckpt_path.string());
    std::istringstream in(fs::exists(csv_path) ? ReadText(csv_path) : std::string());
    std::string line;
    std::getline(in, line);  // header
    while (static_cast<int64_t>(kept_rows.size()) < trainer.episode() && std::getline(in, line)) {
      kept_rows.push_back(line);
    }
    spdlog::info("{}: resumed at episode {}", mname, trainer.episode());
    if (trainer.restored_without_history()) {
      spdlog::warn(
          "{}: {} is a version-3 checkpoint: summary.json's rounds[] and teacher counts will "
          "cover only the episodes after this resume",
          mname, ckpt_path.string());
    }
    if (recorder) recorder->set_next_episode(trainer.episode());
  }
  std::ofstream csv(csv_path, std::ios::trunc);
  csv << EpisodeCsvHeader() << '\n';
  for (const auto& r : kept_rows) csv << r << '\n';

  ProgressLog progress(mname, cfg.rounds, trainer.episode(), trainer.total_episodes());
  // MARL-SA: the learner's network at the end of each round (METHOD.roundK.weights), for the
  // per-round bounds (skylane-eval --others dqn); the per-round evaluation below takes the same
  // bytes from the trainer (trainer.round_weights(), kept in the checkpoint across a resume).
  auto on_episode = [&](const EpisodeRecord& r) {
    csv << EpisodeCsvRow(r) << '\n';
    progress.Add(r);
    if (cfg.method == TrainMethod::kMarlSa && (r.episode + 1) % cfg.episodes_per_round == 0) {
      WriteFileAtomically(
          (run.out / (mname + ".round" + std::to_string(r.round) + ".weights")).string(),
          trainer.WeightBytes(0));
    }
  };
  auto checkpoint = [&](const std::string& bytes) {
    csv.flush();
    WriteFileAtomically(ckpt_path.string(), bytes);
  };
  const auto stop_requested = [] { return g_stop_signal != 0; };
  bool finished = false;
#ifdef SKYLANE_HAVE_CLIENT
  if (run.pool) {
    // Many rooms: episodes end in any order; METHOD.rooms.csv says which room flew each, and the
    // checkpoints are written at round ends only (no episode is in flight there).
    std::ofstream rooms_csv(run.out / (mname + ".rooms.csv"), std::ios::trunc);
    rooms_csv << "episode,room,server,room_seed,room_episode,steps,team_cost,arrived\n";
    auto on_room_episode = [&](const EpisodeRecord& r, const RoomReport& room, uint64_t room_ep) {
      on_episode(r);
      rooms_csv << r.episode << ',' << room.name << ',' << room.server << ',' << room.seed << ','
                << room_ep << ',' << r.steps << ',' << r.team_cost << ',' << r.arrived << '\n';
      rooms_csv.flush();  // read while the run goes on (tests, a watching user)
    };
    auto on_round_end = [&](int) {
      rooms_csv.flush();
      checkpoint(trainer.SerializeState());
    };
    finished = run.pool->Train(&trainer, on_room_episode, on_round_end, stop_requested);
    if (!finished) checkpoint(trainer.SerializeState());
  } else
#endif
  {
    finished = trainer.Run(on_episode, checkpoint, o.checkpoint_every, stop_requested);
  }
  if (recorder) {
    recorder->Close();
    spdlog::info("{}: recorded {} training episode(s) into {}", mname, recorder->recorded(),
                 replay_path.string());
  }
  csv.close();
  if (!finished) {
    spdlog::info(
        "{}: stopped by signal {} at episode {}/{}: checkpoint {} written; --resume "
        "continues from it",
        mname, static_cast<int>(g_stop_signal), trainer.episode(), trainer.total_episodes(),
        ckpt_path.string());
    throw Interrupted{static_cast<int>(g_stop_signal)};
  }
  const double train_s = progress.elapsed_s();
  for (int i = 0; i < trainer.num_learners(); ++i) {
    const std::string name = trainer.num_learners() == 1
                                 ? mname + ".weights"
                                 : mname + "_drone" + std::to_string(i) + ".weights";
    WriteFileAtomically((run.out / name).string(), trainer.WeightBytes(i));
  }

  // Greedy evaluation of the deployed configuration on the held-back tasks.
  auto owned = trainer.EvaluationPolicies(cfg.drones);
  std::vector<Policy*> policies;
  for (auto& p : owned) policies.push_back(p.get());
  World world(run.map.graph, run.eval_world);
  // Flies every held-back task with these policies: the metrics, and the costs against the
  // optimum where it is known.
  auto fly = [&](const std::vector<Policy*>& ps) {
    MetricsAccumulator acc;
    OptimumComparison comparison;
    for (size_t k = 0; k < run.eval_tasks.size(); ++k) {
      const EpisodeStats st = RunEpisode(world, run.eval_tasks[k], ps);
      acc.Add(st);
      if (!run.optimal.cost.empty()) comparison.Add(st, run.optimal.cost[k]);
    }
    return std::make_pair(acc.Summary(), comparison);
  };
  // The short form of a flight's result kept for each configuration.
  auto brief = [](const EvalMetrics& em, const std::optional<double>& r) {
    return json{{"goal_rate", em.goal_rate},
                {"mean_team_cost", em.mean_team_cost},
                {"collision_rate", em.collision_rate},
                {"deadlock_rate", em.deadlock_rate},
                {"cost_ratio", r ? json(*r) : json(nullptr)}};
  };
  const auto [m, comparison] = fly(policies);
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
             {"paper_variant", o.paper}};
  const std::optional<double> ratio = comparison.CostRatio();
  if (ratio) {
    entry["cost_ratio"] = *ratio;
    entry["mean_optimal_cost"] = *comparison.MeanOptimalCostCompared();
    entry["compared_episodes"] = comparison.compared();
  } else {
    entry["cost_ratio"] = nullptr;
  }
  if (trainer.num_learners() > 0) entry["updates"] = trainer.learner(0).updates();
#ifdef SKYLANE_HAVE_CLIENT
  if (run.pool) {
    json rooms = json::array();
    for (const RoomReport& r : run.pool->reports()) {
      rooms.push_back({{"name", r.name},
                       {"server", r.server},
                       {"seed", r.seed},
                       {"created", r.created},
                       {"started", r.started},
                       {"episodes", r.episodes},
                       {"skipped", r.skipped},
                       {"dropped", r.dropped.empty() ? json(nullptr) : json(r.dropped)},
                       {"lost_episode", r.lost_episode >= 0 ? json(r.lost_episode) : json(nullptr)},
                       {"policy_reports", r.policy_reports},
                       {"policy_accepted", r.policy_accepted}});
      spdlog::info("{}: room {} on {} (seed {}): {} episode(s){}", mname, r.name, r.server, r.seed,
                   r.episodes,
                   !r.dropped.empty() ? ", dropped: " + r.dropped
                   : r.started        ? std::string()
                                      : ", never started (its drones did not come)");
    }
    entry["rooms"] = rooms;
    entry["rooms_alive"] = run.pool->alive();
  }
#endif
  if (cfg.method == TrainMethod::kMarlSa) {
    // Round 1's configuration: the learner as drone 0 among search drones (what the round-1
    // bound, skylane-eval --policy best-response, is the best of).
    std::vector<std::unique_ptr<Policy>> mixed;
    mixed.push_back(std::move(owned[0]));
    const auto* learner_policy = dynamic_cast<const DqnPolicy*>(mixed[0].get());
    const int64_t deviations_before = learner_policy ? learner_policy->deviations() : 0;
    const int64_t vetoed_before = learner_policy ? learner_policy->vetoed() : 0;
    for (int i = 1; i < cfg.drones; ++i) {
      mixed.push_back(std::make_unique<SearchPolicy>(run.paths, cfg.search));
    }
    std::vector<Policy*> mp;
    for (auto& p : mixed) mp.push_back(p.get());
    const auto [mm, mcomp] = fly(mp);
    const std::optional<double> mr = mcomp.CostRatio();
    entry["among_search"] = brief(mm, mr);
    spdlog::info("{}: drone 0 among search drones: goal {:.4f} ratio {}", mname, mm.goal_rate,
                 mr ? std::to_string(*mr) : "n/a");
    if (cfg.shield || cfg.shield_lookahead > 0) {
      // The same network without its shield, for what the shield changed (round 1 trains the
      // same with or without one).
      if (learner_policy) {
        // Drone 0's decisions that left the search module's choice, and those its shield vetoed.
        entry["among_search"]["deviations"] = learner_policy->deviations() - deviations_before;
        entry["among_search"]["vetoed"] = learner_policy->vetoed() - vetoed_before;
      }
      mixed[0] = std::make_unique<DqnPolicy>(
          SerializeNetwork(trainer.learner(0).net(),
                           PolicyMetadataJson(trainer.encoder(), trainer.config().dqn.input_skip,
                                              trainer.config().dqn.skip_offset)),
          run.paths, "unshielded copy");
      mp[0] = mixed[0].get();
      const auto [um, ucomp] = fly(mp);
      const std::optional<double> ur = ucomp.CostRatio();
      entry["among_search_unshielded"] = brief(um, ur);
      spdlog::info("{}: the same without its shield: goal {:.4f} ratio {}", mname, um.goal_rate,
                   ur ? std::to_string(*ur) : "n/a");
    }
    // Each round's learner in that round's configuration: drone 0 flies the round's network, the
    // others the search module (round 1) or the previous round's frozen copy (rounds 2..). The
    // rounds finished before a resume come from the checkpoint (all but those of a version-3
    // checkpoint, which has none: warned at the resume).
    const std::vector<std::string>& round_bytes = trainer.round_weights();
    json rounds = json::array();
    for (size_t k = 0; k < round_bytes.size(); ++k) {
      if (round_bytes[k].empty() || (k > 0 && round_bytes[k - 1].empty())) continue;
      std::vector<std::unique_ptr<Policy>> rp;
      rp.push_back(std::make_unique<DqnPolicy>(round_bytes[k], run.paths, "round weights"));
      for (int i = 1; i < cfg.drones; ++i) {
        if (k == 0) {
          rp.push_back(std::make_unique<SearchPolicy>(run.paths, cfg.search));
        } else {
          rp.push_back(std::make_unique<DqnPolicy>(round_bytes[k - 1], run.paths, "round weights"));
        }
      }
      std::vector<Policy*> rptr;
      for (auto& p : rp) rptr.push_back(p.get());
      const auto [rm, rcomp] = fly(rptr);
      json round = brief(rm, rcomp.CostRatio());
      round["round"] = static_cast<int>(k) + 1;
      round["others"] = k == 0 ? "search" : "round " + std::to_string(k);
      rounds.push_back(round);
    }
    entry["rounds"] = rounds;
    if (cfg.teacher_episodes > 0) {
      const TeacherStats& ts = trainer.teacher_stats();
      entry["teacher"] = {{"episodes", ts.episodes},
                          {"unsolved", ts.unsolved},
                          {"demonstrations", ts.demonstrations},
                          {"deviations", ts.deviations},
                          {"outside_mask", ts.outside_mask},
                          {"states_expanded", ts.states_expanded},
                          {"every_round", cfg.teacher_every_round}};
      if (cfg.dagger) {
        entry["teacher"]["dagger"] = {
            {"beta", cfg.dagger_beta}, {"episodes", ts.dagger_episodes},
            {"labels", ts.labels},     {"disagreements", ts.disagreements},
            {"resolves", ts.resolves}, {"resolves_unsolved", ts.resolves_unsolved}};
      }
    }
    if (cfg.distil != DistilSource::kNone) {
      const DistilStats& ds = trainer.distil_stats();
      entry["distil"] = {{"source", ToString(cfg.distil)},
                         {"every", cfg.distil_every},
                         {"depth", cfg.distil_depth},
                         {"weight", cfg.dqn.demo_weight},
                         {"margin", cfg.dqn.margin},
                         {"episodes", ds.episodes},
                         {"labels", ds.labels},
                         {"disagreements", ds.disagreements},
                         {"outside_mask", ds.outside_mask}};
      if (cfg.distil_filter.active() || cfg.distil_search_base) {
        entry["distil"]["min_gain"] = cfg.distil_filter.min_gain;
        entry["distil"]["anchor"] = cfg.distil_filter.anchor;
        entry["distil"]["greedy_only"] = cfg.distil_filter.greedy_only;
        entry["distil"]["search_base"] = cfg.distil_search_base;
        entry["distil"]["unlabelled"] = ds.unlabelled;
        entry["distil"]["anchored"] = ds.anchored;
      }
    }
  }
  spdlog::info(
      "{}: greedy eval on {} tasks: goal {:.4f} cost {:.2f} ratio {} collisions {:.4f} "
      "deadlocks {:.4f} ({} training)",
      mname, m.episodes, m.goal_rate, m.mean_team_cost, ratio ? std::to_string(*ratio) : "n/a",
      m.collision_rate, m.deadlock_rate, FormatDuration(train_s));
  return entry;
}

int Main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("skylane-learner"));
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGINT, OnStopSignal);
  int exit_code = 0;
  const std::optional<LearnerOptions> parsed = ParseLearnerOptions(argc, argv, &exit_code);
  if (!parsed) return exit_code;
  const LearnerOptions& o = *parsed;
  if (o.rules == RuleSetKind::kDrp) return RunDrpLearner(o);  // drp_learner.h
  RunContext run;
  run.options = &o;
  run.trainer = o.trainer;
  TrainerConfig& tc = run.trainer;
  int max_steps = o.max_steps;

#ifdef SKYLANE_HAVE_CLIENT
  std::unique_ptr<client::Client> net_client;
  std::unique_ptr<NetworkEnvironment> net_env;
  std::unique_ptr<RoomPool> pool;
#endif
  if (o.local) {
    run.map = LoadMap(ResolveMapPath(o.map));
  } else if (o.rooms > 0) {
#ifdef SKYLANE_HAVE_CLIENT
    RoomPoolOptions po;
    po.servers = o.servers;
    po.rooms = o.rooms;
    po.prefix = o.room;
    po.map = o.map;
    po.drones = tc.drones;
    po.seed = tc.seed;
    po.vanish_at_goal = tc.world.vanish_at_goal;
    po.max_steps = o.max_steps;
    po.step_timeout = std::chrono::milliseconds(o.step_timeout_ms);
    po.search_rule = ToString(tc.search.rule);
    pool = std::make_unique<RoomPool>(po);
    pool->Open();
    const wire::RoomConfig& rc = pool->config();
    run.map.name = rc.map();
    run.map.graph = pool->graph();
    tc.drones = rc.num_drones();
    const RoomReport& first = pool->reports().front();
    if (first.dropped.empty() && first.seed != tc.seed) {
      spdlog::info("using room {}'s seed {} (not --seed {})", first.name, first.seed, tc.seed);
      tc.seed = first.seed;
    }
    tc.world.vanish_at_goal = rc.vanish_at_goal();
    if (rc.max_steps() > 0) max_steps = rc.max_steps();
    spdlog::info("networked: {} room(s) on {} server(s), {} ({} drones), flying drone 0 in each",
                 pool->alive(), o.servers.size(), run.map.name, tc.drones);
    run.pool = pool.get();
    run.network = pool->broadcast();
#else
    spdlog::error("this skylane-learner was built without the client library: use --local");
    return 2;
#endif
  } else {
    if (o.servers.size() > 1) throw std::invalid_argument("several --server need --rooms");
#ifdef SKYLANE_HAVE_CLIENT
    const auto colon = o.server.rfind(':');
    if (colon == std::string::npos) throw std::invalid_argument("--server must be HOST:PORT");
    client::ClientOptions co;
    co.name = "skylane-learner";
    co.role = wire::ROLE_LEARNER;
    net_client = std::make_unique<client::Client>(co);
    net_client->Connect(o.server.substr(0, colon),
                        static_cast<uint16_t>(std::stoi(o.server.substr(colon + 1))));
    const client::RoomHandle rh = net_client->Join(o.room);
    net_client->ClaimIds({0});
    const wire::RoomConfig& rc = rh.info.config();
    run.map.name = rc.map();
    run.map.graph = rh.graph;
    tc.drones = rc.num_drones();
    if (rc.seed() != tc.seed) {
      spdlog::info("using the room's seed {} (not --seed {})", rc.seed(), tc.seed);
      tc.seed = rc.seed();
    }
    tc.world.vanish_at_goal = rc.vanish_at_goal();
    if (rc.max_steps() > 0) max_steps = rc.max_steps();
    spdlog::info("networked: room {} on {} ({} drones), flying drone 0 from {}", o.room,
                 run.map.name, tc.drones, o.server);
    net_env = std::make_unique<NetworkEnvironment>(net_client.get(), 0,
                                                   std::chrono::milliseconds(o.step_timeout_ms),
                                                   ToString(tc.search.rule));
    run.network = net_env.get();
#else
    spdlog::error("this skylane-learner was built without the client library: use --local");
    return 2;
#endif
  }
  run.paths = std::make_shared<const ShortestPaths>(run.map.graph);
  if (o.lifelong && o.methods.front() == "marl-sa") {  // MARL-SA in a lifelong fleet
    LifelongLearnerOptions lo;
    lo.drones = tc.drones;
    lo.rounds = tc.rounds;
    lo.episodes_per_round = tc.episodes_per_round;
    lo.train_horizon = o.train_horizon;
    lo.horizon = o.horizon;
    lo.order_rate = o.order_rate;
    lo.seed = tc.seed;
    lo.eval_seed = o.eval_seed != 0 ? o.eval_seed : MixSeed(tc.seed, 0x6576616c);
    if (lo.eval_seed == lo.seed) spdlog::warn("--eval-seed equals --seed: not held back");
    lo.eval_episodes = o.eval_episodes;
    lo.world = tc.world;
    lo.search = tc.search;
    lo.dqn = tc.dqn;
    lo.dqn.seed = tc.seed;
    lo.hops = o.hops;
    lo.step_cost = o.step_cost;
    lo.eps_first = tc.eps_start_first;
    lo.eps_later = tc.eps_start_later;
    lo.eps_end = tc.eps_end;
    lo.eps_decay_fraction = tc.eps_decay_fraction;
    lo.train_every = tc.train_every;
    lo.shield_horizon = tc.shield_lookahead;
    lo.team_share = o.team_share;
    lo.fleet_cost = o.fleet_cost;
    lo.deviation_margin = o.deviation_margin;
    lo.eval_last_round_only = o.eval_last_round;
    lo.stop_requested = [] { return g_stop_signal != 0; };
    fs::create_directories(o.out_dir);
    // An earlier run's summary in the folder would make a stopped run look finished.
    fs::remove(fs::path(o.out_dir) / "summary.json");
    json trained;
    try {
      trained = TrainLifelongMarlSa(run.paths, lo, o.out_dir);
    } catch (const LifelongStopped& stop) {
      const int signo = g_stop_signal;
      spdlog::warn(
          "lifelong marl-sa: stopped by signal {} in {}: the finished rounds' weights "
          "(marl-sa.roundK.weights) are in {}, no summary was written (lifelong runs do not "
          "resume)",
          signo, stop.where, o.out_dir);
      return 128 + signo;
    }
    json summary{{"map", run.map.name}, {"map_nodes", run.map.graph->NumNodes()},
                 {"drones", tc.drones}, {"seed", tc.seed},
                 {"mode", "lifelong"},  {"methods", {{"marl-sa", trained}}}};
    WriteFileAtomically((fs::path(o.out_dir) / "summary.json").string(), summary.dump(2) + "\n");
    std::cout << summary.dump() << std::endl;
    return 0;
  }
  if (o.lifelong) {  // the search baseline in lifelong episodes (docs/LIFELONG.md)
    LifelongBaselineOptions lo;
    lo.drones = tc.drones;
    lo.episodes = o.eval_episodes;
    lo.horizon = o.horizon;
    lo.order_rate = o.order_rate;
    lo.seed = tc.seed;
    lo.world = tc.world;
    lo.search = tc.search;
    lo.stop_requested = [] { return g_stop_signal != 0; };
    spdlog::info(
        "lifelong: the search baseline ({} rule), {} episodes of {} steps, {} orders per "
        "1,000 steps",
        ToString(tc.search.rule), lo.episodes, lo.horizon, lo.order_rate);
    if (fs::exists(o.out_dir)) fs::remove(fs::path(o.out_dir) / "summary.json");  // see above
    json m;
    try {
      m = FlyLifelongBaseline(run.paths, lo);
    } catch (const LifelongStopped& stop) {
      const int signo = g_stop_signal;
      spdlog::warn("lifelong search baseline: stopped by signal {} in {}: nothing was written",
                   signo, stop.where);
      return 128 + signo;
    }
    json summary{{"map", run.map.name}, {"map_nodes", run.map.graph->NumNodes()},
                 {"drones", tc.drones}, {"seed", tc.seed},
                 {"mode", "lifelong"},  {"methods", {{"search", m}}}};
    fs::create_directories(o.out_dir);
    WriteFileAtomically((fs::path(o.out_dir) / "summary.json").string(), summary.dump(2) + "\n");
    std::cout << summary.dump() << std::endl;
    return 0;
  }
  tc.world.max_steps = max_steps > 0 ? max_steps : DefaultMaxSteps(*run.paths);
  if (o.shield_lookahead_auto) {
    int longest = 0;
    for (const Edge& e : run.map.graph->edges()) longest = std::max(longest, e.steps);
    tc.shield_lookahead = std::min(longest + 2, kMaxShieldLookahead);
    spdlog::info("lookahead shield: H = {} (longest edge {} steps + 2)", tc.shield_lookahead,
                 longest);
  }
  tc.search.vanish_at_goal = tc.world.vanish_at_goal;
  run.eval_world = tc.world;
  if (o.local && o.train_steps_scale > 0 && o.train_steps_scale < 1) {
    tc.world.max_steps =
        std::max(10, static_cast<int>(std::lround(o.train_steps_scale * tc.world.max_steps)));
  }
  fs::create_directories(o.out_dir);
  run.out = fs::path(o.out_dir);

  // Held-back evaluation tasks (a different stream from the training tasks).
  const uint64_t eval_seed = o.eval_seed != 0 ? o.eval_seed : MixSeed(tc.seed, 0x6576616c);
  if (eval_seed == tc.seed) {
    spdlog::warn(
        "--eval-seed {} equals --seed: the evaluation tasks are the first {} training tasks, not "
        "held back (leave --eval-seed out for a held-back stream)",
        eval_seed, o.eval_episodes);
  }
  for (int k = 0; k < o.eval_episodes; ++k) {
    run.eval_tasks.push_back(GenerateTask(run.map.graph->NumNodes(), tc.drones, eval_seed, k));
  }
  if (!o.no_optimal && o.eval_episodes > 0) {
    const fs::path cache = run.out / ("optimal_" + std::to_string(tc.drones) + "d_" +
                                      std::to_string(eval_seed) + ".json");
    run.optimal = SolveOptimal(run.paths, run.eval_tasks, tc.world, cache, o.solver_ms);
    spdlog::info("optimal solver: {}/{} evaluation tasks solved, median {:.2f} ms",
                 run.optimal.solved, run.eval_tasks.size(), run.optimal.median_ms);
  }

  const fs::path summary_path = run.out / "summary.json";
  json summary = json::object();
  if (fs::exists(summary_path)) {
    try {
      summary = json::parse(ReadText(summary_path));
    } catch (...) {
      summary = json::object();
    }
  }
  summary["map"] = run.map.name;
  summary["map_nodes"] = run.map.graph->NumNodes();
  summary["drones"] = tc.drones;
  summary["seed"] = tc.seed;
  summary["eval_seed"] = eval_seed;
  summary["search_rule"] = ToString(tc.search.rule);  // the other drones' rule (round 1)
  summary["eval_episodes"] = o.eval_episodes;
  if (!run.optimal.cost.empty()) {
    long long sum = 0;
    for (int c : run.optimal.cost) sum += c >= 0 ? c : 0;
    summary["optimal"] = {
        {"solved", run.optimal.solved},
        {"mean_team_cost", run.optimal.solved ? double(sum) / run.optimal.solved : 0.0},
        {"median_ms", run.optimal.median_ms}};
  }
  for (const std::string& mname : o.methods) {
    try {
      summary["methods"][mname] = RunMethod(run, mname);
    } catch (const Interrupted& stop) {
#ifdef SKYLANE_HAVE_CLIENT
      if (net_client) net_client->Goodbye("interrupted");
      if (pool) pool->Close("interrupted");
#endif
      return 128 + stop.signo;  // the shell's convention for "ended by this signal"
    }
#ifdef SKYLANE_HAVE_CLIENT
    catch (const client::ClientError& e) {
      if (e.kind() != client::ErrorKind::kTimeout) throw;
      spdlog::error(
          "{}: {} (--step-timeout-ms {}): the server is stopped, overloaded or unreachable, or "
          "its room waits for a drone; giving up",
          mname, e.what(), o.step_timeout_ms);
      return 1;
    }
#endif
    WriteFileAtomically(summary_path.string(), summary.dump(2) + "\n");
  }
  std::cout << summary.dump() << std::endl;
#ifdef SKYLANE_HAVE_CLIENT
  if (net_client) {
    int accepted = 0;
    for (const auto& r : net_env->reports()) accepted += r.accepted();
    spdlog::info("networked: {} policy reports ({} accepted)", net_env->reports().size(), accepted);
    net_client->Goodbye("training done");
  }
  if (pool) pool->Close("training done");
#endif
  return 0;
}

}  // namespace
}  // namespace skylane::learner

int main(int argc, char** argv) {
  try {
    return skylane::learner::Main(argc, argv);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
