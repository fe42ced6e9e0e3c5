// Registers --policy best-response: drone 0 flies the best action sequence against search drones.
#include <algorithm>
#include <memory>
#include <vector>

#include "common/policy/search_policy.h"
#include "common/solver/best_response.h"
#include "policy_registry.h"

namespace skylane::eval {
namespace {

int64_t g_best_response_states = 300000;

void AddBestResponseOptions(CLI::App& app) {
  app.add_option("--best-response-states", g_best_response_states,
                 "best-response: world states to expand per task before giving up")
      ->check(CLI::PositiveNumber);
}

// Drone 0 replays the cheapest joint run it can force while drones 1.. follow the search module
// (SolveBestResponse); the others fly the search module live, so the replay reproduces that run.
// This is what a perfect MARL-SA learner could reach in round 1.
class BestResponsePolicies : public EpisodePolicies {
 public:
  BestResponsePolicies(const PolicyContext& ctx)
      : world_(ctx.paths->graph_ptr(), ctx.world), search_([&] {
          SearchConfig c;
          c.vanish_at_goal = ctx.world.vanish_at_goal;
          return SearchPolicy(ctx.paths, c);
        }()) {}
  bool Begin(const Task& task) override {
    world_.Reset(task);
    std::vector<Policy*> policies(task.NumDrones(), &search_);
    policies[0] = nullptr;
    const BestResponseResult r = SolveBestResponse(world_, 0, policies, g_best_response_states);
    expanded_.push_back(static_cast<double>(r.expanded));
    if (!r.solved) {
      ++(r.limit_hit ? limit_hit_ : unsolved_);
      return false;
    }
    learner_.Set(r.actions);
    return true;
  }
  Policy* ForDrone(DroneId d) override {
    return d == 0 ? static_cast<Policy*>(&learner_) : &search_;
  }
  void AddStats(nlohmann::json& out) const override {
    std::vector<double> v = expanded_;
    std::sort(v.begin(), v.end());
    out["best_response_unsolvable"] = unsolved_;
    out["best_response_limit_hit"] = limit_hit_;
    out["best_response_median_states"] = v.empty() ? 0.0 : v[v.size() / 2];
    out["best_response_max_states"] = v.empty() ? 0.0 : v.back();
  }

 private:
  World world_;
  SearchPolicy search_;
  ActionSequencePolicy learner_;
  std::vector<double> expanded_;
  int unsolved_ = 0;
  int limit_hit_ = 0;
};

std::unique_ptr<EpisodePolicies> MakeBestResponse(const PolicyContext& ctx) {
  return std::make_unique<BestResponsePolicies>(ctx);
}

const bool kBestResponseRegistered = RegisterPolicy(
    {"best-response",
     "drone 0 flies its best action sequence against search-module drones (an exact bound on "
     "what one learner among them can reach)",
     AddBestResponseOptions, MakeBestResponse});

}  // namespace
}  // namespace skylane::eval
