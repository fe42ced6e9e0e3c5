// Registers --policy best-response: drone 0 flies the best action sequence against drones that
// fly the search module or a frozen DQN (--others search|dqn --weights FILE).
#include <algorithm>
#include <memory>
#include <stdexcept>
#include <vector>

#include "common/core/stats.h"
#include "common/learn/dqn_policy.h"
#include "common/learn/dqn_weights.h"
#include "common/policy/search_policy.h"
#include "common/solver/best_response.h"
#include "dqn_flags.h"
#include "policy_registry.h"
#include "solver_flags.h"

namespace skylane::eval {

namespace {

int64_t g_best_response_states = 300000;
std::string g_others = "search";
std::string g_best_response_search = "astar";

void AddBestResponseOptions(CLI::App& app) {
  app.add_option("--best-response-states", g_best_response_states,
                 "best-response: world states to expand per task before giving up")
      ->check(CLI::PositiveNumber);
  app.add_option("--others", g_others,
                 "best-response: what drones 1.. fly: search (round 1's bound) or dqn (the frozen "
                 "network of --weights FILE: the bound of the round that flies it)");
  app.add_option("--best-response-search", g_best_response_search,
                 "best-response: astar (guided by every drone's shortest path; the default) or "
                 "uniform (uniform-cost search): the same costs, astar in fewer states")
      ->check(CLI::IsMember({"astar", "uniform"}));
}

// Drone 0 replays the cheapest joint run it can force while drones 1.. follow a deterministic
// policy (SolveBestResponse); the others fly that policy live, so the replay reproduces that run.
// With the search module this is what a perfect MARL-SA learner could reach in round 1; with the
// frozen network of round k it is the bound of round k + 1 (whose other drones fly it).
class BestResponsePolicies : public EpisodePolicies {
 public:
  BestResponsePolicies(const PolicyContext& ctx)
      : world_(ctx.paths->graph_ptr(), ctx.world),
        paths_(g_best_response_search == "astar" ? ctx.paths : nullptr),
        search_(ctx.paths, SearchConfigFromFlags(ctx.world)) {
    if (g_others == "dqn") {
      const std::string& file = DqnWeightsFlag();
      if (file.empty())
        throw std::runtime_error("--policy best-response --others dqn needs --weights FILE");
      dqn_ = std::make_unique<DqnPolicy>(ReadWeightsFile(file), ctx.paths, file);
      others_ = dqn_.get();
    } else if (g_others == "search") {
      others_ = &search_;
    } else {
      throw std::runtime_error("--others: expected search or dqn, got '" + g_others + "'");
    }
  }
  bool Begin(const Task& task) override {
    world_.Reset(task);
    std::vector<Policy*> policies(task.NumDrones(), others_);
    policies[0] = nullptr;
    const BestResponseResult r =
        SolveBestResponse(world_, 0, policies, g_best_response_states, paths_.get());
    expanded_.push_back(static_cast<double>(r.expanded));
    if (!r.solved) {
      ++(r.limit_hit ? limit_hit_ : unsolved_);
      return false;
    }
    learner_.Set(r.actions);
    return true;
  }
  Policy* ForDrone(DroneId d) override {
    return d == 0 ? static_cast<Policy*>(&learner_) : others_;
  }
  void AddStats(nlohmann::json& out) const override {
    std::vector<double> v = expanded_;
    std::sort(v.begin(), v.end());
    out["best_response_others"] = g_others;
    out["best_response_search"] = g_best_response_search;
    out["best_response_unsolvable"] = unsolved_;
    out["best_response_limit_hit"] = limit_hit_;
    out["best_response_median_states"] = Median(v);
    out["best_response_max_states"] = v.empty() ? 0.0 : v.back();
  }

 private:
  World world_;
  std::shared_ptr<const ShortestPaths> paths_;  // A*'s bound; null for uniform-cost search
  SearchPolicy search_;
  std::unique_ptr<DqnPolicy> dqn_;
  Policy* others_ = nullptr;  // what drones 1.. fly: search_ or *dqn_
  ActionSequencePolicy learner_;
  std::vector<double> expanded_;
  int unsolved_ = 0;
  int limit_hit_ = 0;
};

std::unique_ptr<EpisodePolicies> MakeBestResponse(const PolicyContext& ctx) {
  RequireSkylaneRules(ctx.world.rules, "--policy best-response");
  return std::make_unique<BestResponsePolicies>(ctx);
}

const bool kBestResponseRegistered = RegisterPolicy(
    {"best-response",
     "drone 0 flies its best action sequence against drones flying the search module or a "
     "frozen DQN (--others; an exact bound on what one learner among them can reach)",
     AddBestResponseOptions, MakeBestResponse});

}  // namespace
}  // namespace skylane::eval
