// Registers --policy bounded-cbs: focal CBS (cost <= w x optimum) replayed in the world.
#include <algorithm>

#include "common/solver/focal_cbs.h"
#include "plan_replay_policies.h"

namespace skylane::eval {
namespace {

FocalOptions g_focal;

void AddFocalOptions(CLI::App& app) {
  app.add_option("--focal-weight", g_focal.weight,
                 "bounded-cbs: suboptimality bound w (cost <= w x optimum), default 1.02")
      ->check(CLI::Range(1.0, 100.0));
  app.add_option("--focal-nodes", g_focal.max_high_nodes,
                 "bounded-cbs: constraint-tree node limit per task")
      ->check(CLI::PositiveNumber);
  app.add_option("--focal-time-ms", g_focal.time_limit_ms,
                 "bounded-cbs: CPU-time limit per task in ms (0 = none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--focal-pair-nodes", g_focal.pair_max_nodes,
                 "bounded-cbs: node limit of the pairwise heuristic's two-drone sub-solves (0 = no "
                 "heuristic)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--focal-incumbent-ms", g_focal.incumbent_ms,
                 "bounded-cbs: CPU budget of the fleet planner's incumbent plan in ms (0 = none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--focal-fallback-ms", g_focal.fallback_ms,
                 "bounded-cbs: CPU budget in ms of the fleet planner's plan to fly when the "
                 "search ends at a limit with no incumbent (0 = none: such a task is unsolved)")
      ->check(CLI::NonNegativeNumber);
}

// Solves each task with FocalCbs and replays the plan, one PlanPolicy per drone.
class FocalPolicies : public PlanReplayPolicies {
 public:
  FocalPolicies(std::shared_ptr<const ShortestPaths> paths, FocalOptions options)
      : solver_(std::move(paths), options) {}
  bool Begin(const Task& task) override {
    last_ = solver_.Solve(task);
    nodes_.push_back(static_cast<double>(last_.high_expanded));
    // A plan not proven within the weight is flown all the same (the incumbent, collision-free).
    if (!Start(task, last_.has_plan(), last_.paths, last_.ms, last_.cpu_ms)) return false;
    if (last_.method == "incumbent") ++by_incumbent_;
    if (!last_.solved()) ++unproven_;
    const double proven = last_.ProvenSuboptimality();
    if (proven <= solver_.options().weight + 1e-9) ++within_weight_;
    cost_ += last_.cost;
    bound_ += last_.lower_bound;
    worst_ = std::max(worst_, proven);
    ++flown_;
    return true;
  }
  void AddStats(nlohmann::json& out) const override {
    AddPlanStats(out, "focal_");
    out["focal_flown"] = flown_;        // tasks with a plan, proven within the weight or not
    out["focal_unproven"] = unproven_;  // flown, the weight not proven within the limit
    out["focal_within_weight"] = within_weight_;  // flown at cost <= weight x proven bound
    out["focal_by_incumbent"] = by_incumbent_;    // flown tasks whose plan is the planner's
    out["focal_weight"] = solver_.options().weight;
    out["focal_time_limit_cpu_ms"] = solver_.options().time_limit_ms;  // 0 = none
    out["focal_incumbent_cpu_ms"] = solver_.options().incumbent_ms;
    out["focal_fallback_cpu_ms"] = solver_.options().fallback_ms;
    out["focal_median_high_nodes"] = Median(nodes_);
    // over flown tasks: plan cost against the proven lower bound (an upper bound of cost/optimum)
    if (bound_ > 0) out["focal_cost_over_proven_bound"] = static_cast<double>(cost_) / bound_;
    out["focal_max_cost_over_proven_bound"] = worst_;
  }
  void AddEpisodeInfo(nlohmann::json& line) const override {
    line["solver_status"] = ToString(last_.status);  // solved: proven within the weight
    line["plan_ms"] = last_.ms;
    line["plan_cpu_ms"] = last_.cpu_ms;
    line["proven_bound"] = last_.lower_bound;  // optimum >= this
    if (last_.has_plan()) {
      line["plan_cost"] = last_.cost;
      line["proven_suboptimality"] = last_.ProvenSuboptimality();  // cost / optimum <= this
    }
    line["plan_high_nodes"] = last_.high_expanded;
    line["plan_method"] = last_.method;
    if (last_.incumbent_cost > 0) line["incumbent_cost"] = last_.incumbent_cost;
  }

 private:
  FocalCbs solver_;
  FocalResult last_;
  std::vector<double> nodes_;
  long long cost_ = 0, bound_ = 0;
  double worst_ = 0.0;
  int by_incumbent_ = 0, flown_ = 0, unproven_ = 0, within_weight_ = 0;
};

std::unique_ptr<EpisodePolicies> MakeFocal(const PolicyContext& ctx) {
  RequireSkylaneRules(ctx.world.rules, "--policy focal");
  FocalOptions o = g_focal;
  o.pairwise_heuristic = o.pair_max_nodes > 0;
  o.vanish_at_goal = ctx.world.vanish_at_goal;
  o.horizon = ctx.world.max_steps;
  return std::make_unique<FocalPolicies>(ctx.paths, o);
}

const bool kFocalRegistered = RegisterPolicy(
    {"bounded-cbs",
     "bounded-suboptimal CBS (focal search, cost <= --focal-weight x optimum) replayed in the "
     "world",
     AddFocalOptions, MakeFocal});

}  // namespace
}  // namespace skylane::eval
