// Registers --policy search (the search module) and --policy optimal (the CBS reference plans).
#include <algorithm>
#include <numeric>

#include "common/core/stats.h"
#include "common/policy/plan_policy.h"
#include "common/policy/search_policy.h"
#include "common/solver/optimal_solver.h"
#include "policy_registry.h"
#include "solver_flags.h"

namespace skylane::eval {
namespace {

std::string g_search_rule = kDefaultSearchRuleName;
const CLI::Option* g_search_rule_option = nullptr;  // to tell a given --search-rule
double g_search_beta = 0.0;
std::string g_gridlock_repair = "on";
const CLI::Option* g_gridlock_repair_option = nullptr;
int64_t g_solver_nodes = SolverOptions{}.max_high_nodes;
double g_solver_ms = 0.0;
int g_solver_joint_drones = SolverOptions{}.joint_max_drones;
int64_t g_solver_pair_nodes = SolverOptions{}.pair_max_nodes;

void AddSearchOptions(CLI::App& app) {
  g_search_rule_option =
      app.add_option(
             "--search-rule", g_search_rule,
             "search: 'fleet' (default: priority inheritance over reservations, does not "
             "deadlock), 'improved' (the rule before the fleet rule) or 'paper' (the paper's rule "
             "read literally; --mode lifelong --policy dqn: only the weights' search_rule)")
          ->check(CLI::IsMember({"improved", "paper", "fleet"}));
  app.add_option("--search-beta", g_search_beta,
                 "search: detour scale beta (0 = automatic; --mode lifelong --policy dqn: "
                 "only 0, the network flies among the rule as it was trained)")
      ->check(CLI::NonNegativeNumber);
  g_gridlock_repair_option =
      app.add_option("--gridlock-repair", g_gridlock_repair,
                     "search, fleet rule: 'on' (default: drones without progress for a while are "
                     "planned together in space-time and fly that plan, docs/SEARCH.md) or 'off' "
                     "(--mode lifelong: always off, 'on' is refused)")
          ->check(CLI::IsMember({"on", "off"}));
}

// The search module shared by every drone; the summary names its rule ("search_rule").
// With the fleet rule, the one shared policy is what the gridlock repair needs (it sees every
// step); the summary adds its counts.
class SearchPolicies : public EpisodePolicies {
 public:
  explicit SearchPolicies(std::unique_ptr<SearchPolicy> policy) : policy_(std::move(policy)) {}
  Policy* ForDrone(DroneId) override { return policy_.get(); }
  void AddStats(nlohmann::json& out) const override {
    out["search_rule"] = ToString(policy_->config().rule);
    const FleetRepair* repair = policy_->repair();
    out["gridlock_repair"] = repair != nullptr;
    if (repair != nullptr) {
      out["gridlock_repairs"] = repair->stats().repairs;
      out["gridlock_repairs_failed"] = repair->stats().failed;
      out["gridlock_repairs_aborted"] = repair->stats().aborted;
      out["gridlock_repaired_drones"] = repair->stats().planned_drones;
    }
  }

 private:
  std::unique_ptr<SearchPolicy> policy_;
};

std::unique_ptr<EpisodePolicies> MakeSearch(const PolicyContext& ctx) {
  SearchConfig config = SearchConfigFromFlags(ctx.world);
  config.gridlock_repair =
      config.rule == SearchRule::kFleet && g_gridlock_repair == "on" && !ctx.lifelong;
  return std::make_unique<SearchPolicies>(std::make_unique<SearchPolicy>(ctx.paths, config));
}

// Plans each task with the optimal solver and replays the plan, one PlanPolicy per drone.
class OptimalPolicies : public EpisodePolicies {
 public:
  OptimalPolicies(std::shared_ptr<const ShortestPaths> paths, SolverOptions options)
      : solver_(std::move(paths), options) {}
  bool Begin(const Task& task) override {
    const SolveResult r = solver_.Solve(task);
    ms_.push_back(r.ms);
    cpu_ms_.push_back(r.cpu_ms);
    nodes_.push_back(static_cast<double>(r.high_expanded));
    drones_.assign(task.NumDrones(), PlanPolicy{});
    last_status_ = r.status;
    last_cost_ = r.cost;
    last_ms_ = r.ms;
    last_method_ = r.solved() ? r.method : "none";
    if (!r.solved()) {
      ++unsolved_;
      return false;
    }
    for (int i = 0; i < task.NumDrones(); ++i) drones_[i].SetPath(r.paths[i]);
    return true;
  }
  Policy* ForDrone(DroneId d) override { return &drones_.at(d); }
  void AddStats(nlohmann::json& out) const override {
    out["solver_unsolved"] = unsolved_;
    out["solver_median_ms"] = Median(ms_);
    out["solver_max_ms"] = ms_.empty() ? 0.0 : *std::max_element(ms_.begin(), ms_.end());
    out["solver_median_cpu_ms"] = Median(cpu_ms_);
    out["solver_max_cpu_ms"] =
        cpu_ms_.empty() ? 0.0 : *std::max_element(cpu_ms_.begin(), cpu_ms_.end());
    out["solver_median_high_nodes"] = Median(nodes_);
    out["solver_time_limit_cpu_ms"] = solver_.options().time_limit_ms;  // 0 = none
    out["solver_node_limit"] = solver_.options().max_high_nodes;
  }
  void AddEpisodeInfo(nlohmann::json& line) const override {
    line["solver_status"] = ToString(last_status_);
    line["plan_ms"] = last_ms_;
    line["plan_method"] = last_method_;  // cbs, joint-astar or none (not flown)
    if (last_status_ == SolveStatus::kSolved) line["optimum"] = last_cost_;  // a proven bound
  }

 private:
  OptimalSolver solver_;
  std::vector<PlanPolicy> drones_;
  std::vector<double> ms_, cpu_ms_, nodes_;
  int unsolved_ = 0;
  SolveStatus last_status_ = SolveStatus::kLimit;
  int last_cost_ = 0;
  double last_ms_ = 0.0;
  std::string last_method_ = "none";
};

void AddSolverOptions(CLI::App& app) {
  app.add_option("--solver-nodes", g_solver_nodes,
                 "optimal / --compare-optimal: CBS node limit per task")
      ->check(CLI::PositiveNumber);
  app.add_option("--solver-joint-drones", g_solver_joint_drones,
                 "optimal / --compare-optimal: hand CBS over to joint A* up to this many drones")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--solver-pair-nodes", g_solver_pair_nodes,
                 "optimal / --compare-optimal: node limit of the pairwise heuristic's two-drone "
                 "sub-solves (0 = no heuristic)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--solver-time-ms", g_solver_ms,
                 "optimal / --compare-optimal: limit per task in ms of CPU time of the solving "
                 "thread, not wall clock (0 = none)")
      ->check(CLI::NonNegativeNumber);
}

std::unique_ptr<EpisodePolicies> MakeOptimal(const PolicyContext& ctx) {
  RequireSkylaneRules(ctx.world.rules, "--policy optimal (the exact CBS)");
  return std::make_unique<OptimalPolicies>(ctx.paths, SolverOptionsFromFlags(ctx.world));
}

const bool kSearchRegistered = RegisterPolicy(
    {"search", "the search module (coll(V), priorities, yielding)", AddSearchOptions, MakeSearch});
const bool kOptimalRegistered = RegisterPolicy(
    {"optimal", "optimal CBS plans replayed in the world", AddSolverOptions, MakeOptimal});

}  // namespace

SearchConfig SearchConfigFromFlags(const WorldConfig& world) {
  SearchConfig config;
  config.beta = g_search_beta;
  config.vanish_at_goal = world.vanish_at_goal;
  config.rule = ParseSearchRule(g_search_rule);
  return config;
}

std::string GridlockRepairFlagGiven() {
  return g_gridlock_repair_option != nullptr && g_gridlock_repair_option->count() > 0
             ? g_gridlock_repair
             : std::string();
}

std::string SearchRuleFlagGiven() {
  return g_search_rule_option != nullptr && g_search_rule_option->count() > 0 ? g_search_rule
                                                                              : std::string();
}

SolverOptions SolverOptionsFromFlags(const WorldConfig& world) {
  SolverOptions o;
  o.vanish_at_goal = world.vanish_at_goal;
  o.max_high_nodes = g_solver_nodes;
  o.time_limit_ms = g_solver_ms;
  o.joint_max_drones = g_solver_joint_drones;
  o.pair_max_nodes = g_solver_pair_nodes;
  o.pairwise_heuristic = g_solver_pair_nodes > 0;
  return o;
}

}  // namespace skylane::eval
