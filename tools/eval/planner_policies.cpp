// Registers --policy planner: the fleet planner (prioritised SIPP, anytime) replayed in the world.
#include "common/solver/sipp_planner.h"
#include "plan_replay_policies.h"

namespace skylane::eval {
namespace {

PlannerOptions g_planner;

void AddPlannerOptions(CLI::App& app) {
  app.add_option("--planner-ms", g_planner.time_budget_ms,
                 "planner: anytime budget per task in ms of CPU time (a first plan is always "
                 "finished)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--planner-iterations", g_planner.max_iterations,
                 "planner: restarts + repairs per task after the first attempt")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--planner-patience", g_planner.patience,
                 "planner: stop after this many iterations without a better plan")
      ->check(CLI::PositiveNumber);
  app.add_option("--planner-neighbourhood", g_planner.neighbourhood,
                 "planner: drones replanned together by one repair")
      ->check(CLI::PositiveNumber);
  app.add_option("--planner-kinds", g_planner.neighbourhood_kinds,
                 "planner: neighbourhood kinds a repair may draw, bits 1 blocking, 2 junction, "
                 "4 random (0 = all)")
      ->check(CLI::Range(0, 7));
  app.add_flag("!--planner-fixed-weights", g_planner.adaptive,
               "planner: draw the neighbourhood kinds uniformly instead of by their past gains");
  app.add_flag("!--planner-no-repair", g_planner.repair,
               "planner: random restarts of the priority order only, no neighbourhood repair");
  app.add_option("--planner-seed", g_planner.seed, "planner: seed of orders and neighbourhoods");
  app.add_option("--planner-threads", g_planner.threads,
                 "planner: planning threads (first orders side by side, repairs in deterministic "
                 "rounds); --planner-ms is then the CPU time of all of them together")
      ->check(CLI::Range(1, 64));
  app.add_option("--planner-round-expansions", g_planner.round_expansions,
                 "planner: SIPP expansions per thread and repair round (--planner-threads > 1)")
      ->check(CLI::PositiveNumber);
}

// Plans each task with the SippPlanner and replays it, one PlanPolicy per drone.
class PlannerPolicies : public PlanReplayPolicies {
 public:
  PlannerPolicies(std::shared_ptr<const ShortestPaths> paths, PlannerOptions options)
      : planner_(std::move(paths), options) {}
  bool Begin(const Task& task) override {
    last_ = planner_.Plan(task);
    first_ms_.push_back(last_.first_ms);
    first_cpu_ms_.push_back(last_.first_cpu_ms);
    if (!Start(task, last_.solved(), last_.paths, last_.ms, last_.cpu_ms)) return false;
    planned_cost_ += last_.cost;
    first_cost_ += last_.first_cost;
    lower_bound_ += last_.lower_bound;
    ++solved_;
    return true;
  }
  void AddStats(nlohmann::json& out) const override {
    AddPlanStats(out, "planner_");
    out["planner_budget_cpu_ms"] = planner_.options().time_budget_ms;
    // the budget and every planner CPU figure are CPU time summed over the planning threads
    out["planner_threads"] = planner_.options().threads;
    out["planner_budget_scope"] = "total CPU of all planning threads";
    out["planner_median_first_ms"] = Median(first_ms_);
    out["planner_median_first_cpu_ms"] = Median(first_cpu_ms_);
    out["planner_max_first_cpu_ms"] = Max(first_cpu_ms_);
    // over solved tasks: planned cost and first plan's cost against the sum of shortest paths
    if (solved_ > 0 && lower_bound_ > 0) {
      out["planner_cost_over_bound"] = static_cast<double>(planned_cost_) / lower_bound_;
      out["planner_first_cost_over_bound"] = static_cast<double>(first_cost_) / lower_bound_;
    }
  }
  void AddEpisodeInfo(nlohmann::json& line) const override {
    line["solver_status"] = ToString(last_.status);
    line["plan_ms"] = last_.ms;
    line["plan_cpu_ms"] = last_.cpu_ms;
    line["plan_method"] = last_.solved() ? "planner" : "none";  // none: not flown
    if (last_.solved()) {
      line["plan_cost"] = last_.cost;
      line["plan_first_cost"] = last_.first_cost;
    }
    line["plan_attempts"] = last_.attempts;
    line["plan_repairs"] = last_.repairs;
    line["plan_expansions"] = last_.expansions;
    line["plan_threads"] = last_.threads;
    if (last_.threads > 1) {
      line["plan_rounds"] = last_.rounds;
      line["plan_merged"] = last_.merged;
    }
    for (int k = 0; k < kNumNeighbourhoodKinds; ++k) {
      const std::string kind = ToString(static_cast<NeighbourhoodKind>(k));
      line["plan_repairs_" + kind] = last_.kind_repairs[k];
      line["plan_gain_" + kind] = last_.kind_gain[k];
    }
  }

 private:
  SippPlanner planner_;
  PlannerResult last_;
  std::vector<double> first_ms_, first_cpu_ms_;
  long long planned_cost_ = 0, first_cost_ = 0, lower_bound_ = 0;
  int solved_ = 0;
};

std::unique_ptr<EpisodePolicies> MakePlanner(const PolicyContext& ctx) {
  RequireSkylaneRules(ctx.world.rules, "--policy planner (prioritised SIPP)");
  PlannerOptions o = g_planner;
  o.vanish_at_goal = ctx.world.vanish_at_goal;
  o.horizon = ctx.world.max_steps;
  return std::make_unique<PlannerPolicies>(ctx.paths, o);
}

const bool kPlannerRegistered = RegisterPolicy(
    {"planner",
     "the fleet planner: prioritised planning with safe intervals, restarts and repair (anytime)",
     AddPlannerOptions, MakePlanner});

}  // namespace
}  // namespace skylane::eval
