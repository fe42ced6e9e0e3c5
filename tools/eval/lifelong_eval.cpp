#include "lifelong_eval.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <stdexcept>

#include "common/core/cpu_clock.h"
#include "common/core/rng.h"
#include "common/core/stats.h"
#include "common/core/task.h"
#include "common/learn/dqn_weights.h"
#include "common/learn/lifelong_dqn_policy.h"
#include "common/learn/lifelong_dqn_weights.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/policy/fleet_step.h"
#include "common/policy/policy.h"
#include "common/replay/replay_writer.h"
#include "common/solver/windowed_planner.h"
#include "dqn_flags.h"
#include "solver_flags.h"

namespace skylane::eval {

namespace {

using nlohmann::json;

// The ceiling's driver: every drone flies a shortest path to its goal, blind to the others.
class ShortestPathDriver final : public Policy {
 public:
  explicit ShortestPathDriver(std::shared_ptr<const ShortestPaths> paths)
      : paths_(std::move(paths)) {}
  NodeId Act(const Observation& obs) override {
    const DroneState& d = obs.me();
    if (d.pos.OnEdge()) return d.pos.next;
    if (!d.Active() || d.pos.node == d.goal) return d.pos.node;
    const NodeId next = paths_->NextHop(d.pos.node, d.goal);
    return next == kNoNode ? d.pos.node : next;
  }
  std::string name() const override { return "shortest-path"; }

 private:
  std::shared_ptr<const ShortestPaths> paths_;
};

// `--policy windowed` is a lifelong controller, not a per-drone policy: registered so that
// --policy accepts it, refused in one-shot runs.
class LifelongOnly final : public EpisodePolicies {
 public:
  Policy* ForDrone(DroneId) override { return nullptr; }
};
const bool kWindowedRegistered = RegisterPolicy(
    {"windowed",
     "lifelong only: the windowed planner, prioritised safe-interval plans of every drone's next "
     "--window steps, replanned every --replan steps and on each new goal, idle drones making way, "
     "under --step-budget-ms (docs/LIFELONG.md)",
     nullptr, [](const PolicyContext&) -> std::unique_ptr<EpisodePolicies> {
       throw std::invalid_argument("--policy windowed runs --mode lifelong only");
     }});

// Decides one step's joint action from the world.
using Decide = std::function<void(const World&, std::vector<NodeId>*)>;

// --policy dqn --weights FILE: a network skylane-learner --mode lifelong --method marl-sa wrote
// (encoder lifelong-v1), flown by every drone (or by drone 0 only, --dqn-among-search) through
// its lookahead shield, as the learner's evaluation flies it; the other drones, the shield's
// look-ahead and the network's hint are the fleet rule it was trained among (the weights'
// search_rule, without the gridlock repair, at the automatic detour scale; another --search-rule
// and a non-zero --search-beta are refused), its shield's look-ahead and deviation margin the
// weights'. One-shot weights are refused.
class LifelongNetwork {
 public:
  LifelongNetwork(std::shared_ptr<const ShortestPaths> paths, const WorldConfig& world)
      : file_(DqnWeightsFlag()),
        weights_(Load(file_, paths)),
        policy_(paths, weights_, Search(file_, world, weights_)),
        net_(LifelongActingDqn(weights_, policy_.encoder())),
        among_search_(DqnAmongSearchFlag()) {}

  void Begin(int drones) {
    policy_.Begin(drones);
    flies_.assign(drones, among_search_ ? 0 : 1);
    if (drones > 0) flies_[0] = 1;
  }
  void Decide(const World& world, std::vector<NodeId>* actions) {
    policy_.Decide(world, net_, flies_, actions, &counts_);
  }
  void AfterStep(const World& world) {
    for (const OrderEvent& e : LifelongOf(world)->events()) {
      if (e.kind == OrderEvent::Kind::kDelivered && flies_[e.drone]) ++network_deliveries_;
    }
  }
  json Stats() const {
    return {{"weights", file_},
            {"encoder", kLifelongEncoderName},
            {"flown_by", among_search_ ? "drone 0" : "every drone"},
            {"search_rule", ToString(weights_.search_rule)},
            {"hops", weights_.hops},
            {"shield_lookahead", policy_.shield_horizon()},
            {"deviation_margin", policy_.deviation_margin()},
            {"network_deliveries", network_deliveries_},
            {"decisions", counts_.decisions},
            {"deviations", counts_.deviations},
            {"shield_refused", counts_.refused}};
  }

 private:
  static LifelongDqnWeights Load(const std::string& file,
                                 const std::shared_ptr<const ShortestPaths>& paths) {
    if (file.empty()) throw std::runtime_error("--policy dqn needs --weights FILE");
    const std::string given = DqnOneShotOnlyFlagGiven();
    if (!given.empty()) {
      throw std::invalid_argument(given + ": one-shot networks only, not --mode lifelong");
    }
    return LifelongWeightsFromBytes(ReadWeightsFile(file), paths, file);
  }
  // The weights' fleet rule; a --search-rule that is not it is refused (the network's hint and
  // inputs, the others' moves and the shield's look-ahead are that rule's).
  static SearchConfig Search(const std::string& file, const WorldConfig& world,
                             const LifelongDqnWeights& w) {
    const std::string flag = SearchRuleFlagGiven();
    if (!flag.empty() && ParseSearchRule(flag) != w.search_rule) {
      throw std::invalid_argument(
          file + ": trained among the " + ToString(w.search_rule) +
          " rule (metadata \"search_rule\"), --search-rule says " + flag +
          ": lifelong drones fly among the rule they were trained with (drop --search-rule or "
          "give --search-rule " +
          ToString(w.search_rule) + ")");
    }
    if (SearchConfigFromFlags(world).beta != 0) {
      throw std::invalid_argument(
          file +
          ": --search-beta: lifelong networks fly among the fleet rule as skylane-learner "
          "trained them (the automatic detour scale); drop --search-beta");
    }
    SearchConfig sc = SearchConfigFromFlags(world);
    sc.rule = w.search_rule;
    sc.vanish_at_goal = false;
    sc.gridlock_repair = false;
    return sc;
  }

  std::string file_;
  LifelongDqnWeights weights_;
  LifelongDqnPolicy policy_;
  Dqn net_;
  bool among_search_;
  std::vector<char> flies_;
  LifelongDqnCounts counts_;
  int64_t network_deliveries_ = 0;
};

struct EpisodeFigures {
  LifelongStats stats;
  int64_t deadline_misses = 0;
  int64_t open_at_end = 0;
  int steps = 0;
  bool ended_by_collision = false;
  std::vector<double> plan_cpu_ms;  // per step: the CPU time of every drone's Act
};

// Records one episode into `recorder` (created with the first world's header) when asked.
struct Recording {
  const LifelongRun* run = nullptr;
  std::unique_ptr<ReplayWriter> writer;
  bool Wanted(int k) const {
    return !run->record_path.empty() && (run->record_max == 0 || k < run->record_max);
  }
  void Begin(int k, const World& world) {
    if (!writer) {
      ReplayHeader h;
      h.map = run->map->name;
      SetHeaderWorld(world, &h);
      h.seed = run->seed;
      h.policy = run->policy_name;
      h.version = run->version;
      h.graph = run->map->graph;
      writer = std::make_unique<ReplayWriter>(run->record_path, h);
    }
    writer->BeginEpisode(k, world);
  }
};

Decide PerDrone(std::vector<Policy*> policies) {
  return [policies](const World& world, std::vector<NodeId>* actions) {
    for (DroneId i = 0; i < static_cast<DroneId>(policies.size()); ++i) {
      (*actions)[i] = policies[i]->Act(Observe(world, i));
    }
  };
}

EpisodeFigures Fly(const LifelongRun& run, const LifelongFlags& flags, const LifelongConfig& lc,
                   const Task& task, const Decide& decide, Recording* record = nullptr, int k = 0,
                   LifelongNetwork* network = nullptr) {
  WorldConfig wc = run.world;
  wc.max_steps = flags.horizon;
  World world = MakeLifelongWorld(run.paths, wc, lc);
  world.Reset(task);
  if (record) record->Begin(k, world);
  const LifelongRules& rules = *LifelongOf(world);
  EpisodeFigures f;
  std::vector<NodeId> actions(task.NumDrones());
  f.plan_cpu_ms.reserve(flags.horizon);
  while (!world.done()) {
    const double cpu0 = ThreadCpuMs();
    decide(world, &actions);
    f.plan_cpu_ms.push_back(ThreadCpuMs() - cpu0);
    const StepResult r = world.Step(actions);
    if (network) network->AfterStep(world);
    if (record) record->writer->Step(world, actions, r);
  }
  if (record) record->writer->EndEpisode(world);
  f.stats = rules.stats();
  f.steps = world.step();
  f.deadline_misses = rules.DeadlineMisses(world.step());
  f.open_at_end = f.stats.released - f.stats.delivered - f.stats.dropped;
  f.ended_by_collision = world.terminated();
  return f;
}

double Mean(const std::vector<int>& v) {
  if (v.empty()) return 0.0;
  double s = 0;
  for (int x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::vector<double> AsDoubles(const std::vector<int>& v) { return {v.begin(), v.end()}; }

json Summary(const std::vector<EpisodeFigures>& runs) {
  LifelongStats all;
  std::vector<double> cpu;
  int64_t steps = 0, misses = 0, open = 0;
  int collided = 0;
  for (const EpisodeFigures& f : runs) {
    const LifelongStats& s = f.stats;
    all.released += s.released;
    all.assigned += s.assigned;
    all.picked_up += s.picked_up;
    all.delivered += s.delivered;
    all.dropped += s.dropped;
    all.service_steps.insert(all.service_steps.end(), s.service_steps.begin(),
                             s.service_steps.end());
    all.wait_steps.insert(all.wait_steps.end(), s.wait_steps.begin(), s.wait_steps.end());
    all.drone_steps += s.drone_steps;
    all.idle_drone_steps += s.idle_drone_steps;
    all.longest_stuck = std::max(all.longest_stuck, s.longest_stuck);
    all.collisions += s.collisions;
    cpu.insert(cpu.end(), f.plan_cpu_ms.begin(), f.plan_cpu_ms.end());
    steps += f.steps;
    misses += f.deadline_misses;
    open += f.open_at_end;
    collided += f.ended_by_collision ? 1 : 0;
  }
  json out;
  out["steps"] = steps;
  out["orders_released"] = all.released;
  out["deliveries"] = all.delivered;
  out["deliveries_per_1000_steps"] = steps > 0 ? 1000.0 * all.delivered / steps : 0.0;
  out["mean_service_steps"] = Mean(all.service_steps);
  out["p95_service_steps"] = Percentile(AsDoubles(all.service_steps), 0.95);
  out["mean_wait_steps"] = Mean(all.wait_steps);
  out["deadline_misses"] = misses;
  out["orders_open_at_end"] = open;
  out["orders_dropped"] = all.dropped;
  out["collisions"] = all.collisions;
  out["episodes_ended_by_collision"] = collided;
  out["idle_fraction"] =
      all.drone_steps > 0 ? static_cast<double>(all.idle_drone_steps) / all.drone_steps : 0.0;
  out["longest_stuck_steps"] = all.longest_stuck;
  double mean_cpu = 0;
  for (double c : cpu) mean_cpu += c;
  out["plan_cpu_ms_mean"] = cpu.empty() ? 0.0 : mean_cpu / cpu.size();
  out["plan_cpu_ms_p99"] = Percentile(cpu, 0.99);
  out["plan_cpu_ms_max"] = cpu.empty() ? 0.0 : *std::max_element(cpu.begin(), cpu.end());
  return out;
}

json WindowedJson(const WindowedStats& w) {
  json j;
  j["steps"] = w.steps;
  j["steps_on_plan"] = w.steps_on_plan;
  j["steps_on_last_plan"] = w.steps_on_last_plan;
  j["steps_on_fleet_rule"] = w.steps_on_fleet_rule;
  j["replans"] = w.replans;
  j["partial_replans"] = w.partial_replans;
  j["plans"] = w.plans;
  j["budget_exhausted"] = w.budget_exhausted;
  j["infeasible"] = w.infeasible;
  j["unsafe"] = w.unsafe;
  j["restarts"] = w.restarts;
  j["expansions"] = w.expansions;
  return j;
}

void Accumulate(const WindowedStats& w, WindowedStats* total) {
  total->steps += w.steps;
  total->steps_on_plan += w.steps_on_plan;
  total->steps_on_last_plan += w.steps_on_last_plan;
  total->steps_on_fleet_rule += w.steps_on_fleet_rule;
  total->replans += w.replans;
  total->partial_replans += w.partial_replans;
  total->plans += w.plans;
  total->budget_exhausted += w.budget_exhausted;
  total->infeasible += w.infeasible;
  total->unsafe += w.unsafe;
  total->restarts += w.restarts;
  total->expansions += w.expansions;
}

json EpisodeLine(int k, const EpisodeFigures& f) {
  json line = Summary({f});
  line["episode"] = k;
  return line;
}

}  // namespace

void AddLifelongOptions(CLI::App& app, LifelongFlags* f) {
  app.add_option("--mode", f->mode,
                 "one-shot (each drone flies one task) or lifelong (orders keep arriving; "
                 "docs/LIFELONG.md)")
      ->check(CLI::IsMember({"one-shot", "lifelong"}));
  app.add_option("--horizon", f->horizon, "lifelong: steps per episode")
      ->check(CLI::Range(1, 10'000'000));
  app.add_option("--order-rate", f->order_rate,
                 "lifelong: mean order arrivals per 1,000 steps (a seeded Poisson stream)")
      ->check(CLI::Range(1e-6, 1e6));
  app.add_option("--orders", f->orders_file,
                 "lifelong: orders from a file instead (CSV step,pickup,dropoff[,deadline] or "
                 "JSON lines)")
      ->check(CLI::ExistingFile);
  app.add_option("--depots", f->depots,
                 "lifelong: pick-up nodes of the stream (default: any node)");
  app.add_option("--deadline", f->deadline_steps,
                 "lifelong: each streamed order's deadline, in steps after its arrival (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--assigner", f->assigner, "lifelong: the assignment rule (nearest)")
      ->check(CLI::IsMember({"nearest"}));
  app.add_option("--make-way", f->make_way,
                 "lifelong: idle drones move out of the way (on: the world lets them; the fleet "
                 "rule pushes them like undecided drones, the windowed planner plans them); auto: "
                 "on for --policy windowed only")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  app.add_option("--window", f->window,
                 "lifelong, --policy windowed: steps within which plans are collision-free")
      ->check(CLI::Range(1, 100000));
  app.add_option("--replan", f->replan,
                 "lifelong, --policy windowed: full replan every this many steps (<= --window)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--step-budget-ms", f->step_budget_ms,
                 "lifelong, --policy windowed: CPU time one step may spend planning (0: no "
                 "limit); past it the last valid plan, else the fleet rule, decides the step")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--step-budget-expansions", f->step_budget_expansions,
                 "lifelong, --policy windowed: search expansions one step may spend (0: no "
                 "limit); a budget that does not depend on the machine's load")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--windowed-priority", f->windowed_priority,
                 "lifelong, --policy windowed: the planning order of busy drones: oldest (order "
                 "first assigned first) or nearest (fewer remaining steps first)")
      ->check(CLI::IsMember({"oldest", "nearest"}));
  app.add_flag("--ceiling", f->ceiling,
               "lifelong: also fly the same orders and assignment with collisions off and every "
               "drone on its shortest path, and report the ratio to that ceiling");
}

json RunLifelong(const LifelongRun& run, const LifelongFlags& flags) {
  if (run.world.rules != RuleSetKind::kSkylane) {
    throw std::invalid_argument("--mode lifelong runs under skylane rules only (not --rules drp)");
  }
  const bool windowed = run.policy_name == "windowed";
  if (run.policy_name != "search" && run.policy_name != "dqn" && !windowed) {
    throw std::invalid_argument(
        "--mode lifelong flies decentralised policies (search, dqn) or the windowed planner "
        "(windowed), not " +
        run.policy_name + ", which plans one-shot tasks");
  }
  const bool make_way = flags.MakeWay(run.policy_name);
  if (make_way && run.policy_name == "dqn") {
    throw std::invalid_argument("--make-way on: the dqn policy does not move idle drones");
  }
  if (make_way && !run.record_path.empty()) {
    throw std::invalid_argument(
        "--record: replays do not record that idle drones may move (--make-way); run without "
        "--record or with --make-way off");
  }
  if (windowed && flags.replan > flags.window) {
    throw std::invalid_argument("--replan " + std::to_string(flags.replan) + " exceeds --window " +
                                std::to_string(flags.window));
  }
  const int nodes = run.map->graph->NumNodes();
  if (run.drones > nodes) {
    throw std::invalid_argument("--drones " + std::to_string(run.drones) + " exceeds the " +
                                std::to_string(nodes) + " nodes of " + run.map->source);
  }
  std::vector<Order> file_orders;
  if (!flags.orders_file.empty()) file_orders = ReadOrders(flags.orders_file, nodes);
  PolicyContext ctx{run.map, run.paths, run.world};
  ctx.world.vanish_at_goal = false;  // lifelong drones stay in the world
  ctx.world.max_steps = flags.horizon;
  ctx.lifelong = true;  // the search policy without the gridlock repair (docs/SEARCH.md item 8)
  if (GridlockRepairFlagGiven() == "on") {
    throw std::invalid_argument(
        "--gridlock-repair on: lifelong drones fly the fleet rule without the gridlock repair "
        "(docs/SEARCH.md, item 8); drop the flag or give --gridlock-repair off");
  }
  std::unique_ptr<EpisodePolicies> policies;
  std::unique_ptr<WindowedPlanner> planner;
  std::unique_ptr<FleetStep> fleet;  // --policy search --make-way on: the yielding fleet rule
  std::unique_ptr<LifelongNetwork> network;  // --policy dqn
  if (windowed) {
    WindowedOptions wo;
    wo.window = flags.window;
    wo.replan = flags.replan;
    wo.step_budget_ms = flags.step_budget_ms;
    wo.step_budget_expansions = flags.step_budget_expansions;
    wo.make_way = make_way;
    wo.priority = flags.windowed_priority == "nearest" ? WindowedPriority::kNearestGoal
                                                       : WindowedPriority::kOldestOrder;
    planner = std::make_unique<WindowedPlanner>(run.paths, wo);
  } else if (make_way) {
    fleet = std::make_unique<FleetStep>(run.paths, /*vanish_at_goal=*/false);
    fleet->set_idle_yield(true);
  } else if (run.policy_name == "dqn") {
    network = std::make_unique<LifelongNetwork>(run.paths, ctx.world);
  } else {
    policies = FindPolicy(run.policy_name)->make(ctx);
  }
  WindowedStats windowed_total;
  ShortestPathDriver driver(run.paths);
  std::ofstream per_episode;
  if (!run.per_episode_path.empty()) {
    per_episode.open(run.per_episode_path);
    if (!per_episode) {
      throw std::runtime_error("--per-episode: cannot write " + run.per_episode_path);
    }
  }
  std::vector<EpisodeFigures> flown, ceiling;
  Recording recording;
  recording.run = &run;
  for (int k = 0; k < run.episodes; ++k) {
    Task task = GenerateTask(nodes, run.drones, run.seed, k);  // its starts place the drones
    LifelongConfig lc;
    lc.assigner = flags.assigner;
    lc.orders = file_orders;
    lc.stream.rate_per_1000_steps = flags.order_rate;
    lc.stream.depots.assign(flags.depots.begin(), flags.depots.end());
    lc.stream.deadline_steps = flags.deadline_steps;
    lc.stream.seed = MixSeed(run.seed, static_cast<uint64_t>(k));
    lc.idle_moves = make_way;
    Decide decide;
    if (planner) {
      planner->Reset();
      decide = [&planner](const World& world, std::vector<NodeId>* actions) {
        planner->Act(world, actions);
      };
    } else if (fleet) {
      decide = [&fleet](const World& world, std::vector<NodeId>* actions) {
        fleet->Decide(world.drones(), actions);
      };
    } else if (network) {
      network->Begin(task.NumDrones());
      decide = [&network](const World& world, std::vector<NodeId>* actions) {
        network->Decide(world, actions);
      };
    } else {
      if (!policies->Begin(task)) throw std::runtime_error("the policy refused the episode");
      std::vector<Policy*> ps(task.NumDrones());
      for (int i = 0; i < task.NumDrones(); ++i) ps[i] = policies->ForDrone(i);
      decide = PerDrone(ps);
    }
    flown.push_back(Fly(run, flags, lc, task, decide, recording.Wanted(k) ? &recording : nullptr, k,
                        network.get()));
    json line = EpisodeLine(k, flown.back());
    if (planner) {
      const WindowedStats& w = planner->stats();
      line["windowed"] = WindowedJson(w);
      Accumulate(w, &windowed_total);
    }
    if (flags.ceiling) {
      LifelongConfig free = lc;
      free.collisions = false;
      free.idle_moves = false;
      ceiling.push_back(
          Fly(run, flags, free, task, PerDrone(std::vector<Policy*>(task.NumDrones(), &driver))));
      line["ceiling_deliveries"] = ceiling.back().stats.delivered;
    }
    if (per_episode.is_open()) per_episode << line.dump() << '\n';
    if (!run.quiet) {
      std::fprintf(stderr,
                   "[skylane-eval] lifelong episode %d/%d: %lld deliveries, %lld collisions\n",
                   k + 1, run.episodes, static_cast<long long>(flown.back().stats.delivered),
                   static_cast<long long>(flown.back().stats.collisions));
    }
  }
  if (recording.writer) {
    recording.writer->Close();
    if (!run.quiet) {
      std::fprintf(stderr, "[skylane-eval] recorded %d episodes in %s\n",
                   recording.writer->episodes(), run.record_path.c_str());
    }
  }
  json out = Summary(flown);
  out["mode"] = "lifelong";
  out["policy"] = run.policy_name;
  out["map"] = run.map->name;
  out["episodes"] = run.episodes;
  out["drones"] = run.drones;
  out["horizon"] = flags.horizon;
  out["assigner"] = flags.assigner;
  if (flags.orders_file.empty()) {
    out["order_rate_per_1000_steps"] = flags.order_rate;
    out["seed"] = run.seed;
  } else {
    out["orders"] = flags.orders_file;
  }
  if (flags.ceiling) {
    const json c = Summary(ceiling);
    out["ceiling"] = c;
    const double cd = c["deliveries"].get<double>();
    out["deliveries_over_ceiling"] = cd > 0 ? out["deliveries"].get<double>() / cd : 0.0;
  }
  out["make_way"] = make_way;
  if (planner) {
    json w = WindowedJson(windowed_total);
    w["window"] = flags.window;
    w["replan"] = flags.replan;
    w["step_budget_ms"] = flags.step_budget_ms;
    w["step_budget_expansions"] = flags.step_budget_expansions;
    w["priority"] = flags.windowed_priority;
    out["windowed"] = w;
  }
  if (policies) policies->AddStats(out);
  if (network) out["dqn"] = network->Stats();
  return out;
}

}  // namespace skylane::eval
