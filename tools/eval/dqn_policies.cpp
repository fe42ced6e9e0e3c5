// Registers --policy dqn --weights FILE: a frozen greedy DQN (skylane-learner's saved weights),
// flown by every drone or (--dqn-among-search) by drone 0 among search-module drones. One-shot
// networks fly here; lifelong ones (encoder lifelong-v1) in --mode lifelong (lifelong_eval.cpp).
#include <memory>
#include <stdexcept>

#include "common/learn/dqn_policy.h"
#include "common/learn/dqn_weights.h"
#include "common/learn/lifelong_dqn_weights.h"
#include "common/policy/search_policy.h"
#include "dqn_flags.h"
#include "policy_registry.h"

namespace skylane::eval {

namespace {
std::string g_weights;
int g_plan_depth = -1;
std::string g_plan_others;
bool g_plan_search_base = false;
bool g_among_search = false;
std::string g_others_weights;
}  // namespace

const std::string& DqnWeightsFlag() { return g_weights; }
bool DqnAmongSearchFlag() { return g_among_search; }
std::string DqnOneShotOnlyFlagGiven() {
  if (g_plan_depth >= 0) return "--plan-depth";
  if (!g_plan_others.empty()) return "--plan-others";
  if (g_plan_search_base) return "--plan-search-base";
  if (!g_others_weights.empty()) return "--others-weights";
  return "";
}

namespace {

void AddDqnOptions(CLI::App& app) {
  app.add_option("--weights", g_weights,
                 "dqn: weights file written by skylane-learner (one-shot networks; with --mode "
                 "lifelong, lifelong ones: skylane-learner --mode lifelong --method marl-sa)");
  app.add_option(
         "--plan-depth", g_plan_depth,
         "dqn, one-shot only: decision-time rollout depth (the drone's own decisions tried in a "
         "copy of the world and flown on greedy, the cheapest taken; 0 = greedy; default: "
         "as the weights file says)")
      ->check(CLI::Range(0, kMaxPlanDepth));
  app.add_option("--plan-others", g_plan_others,
                 "dqn, one-shot only: what the other drones fly in the rollout: search or network "
                 "(default: "
                 "what they fly here: search with --dqn-among-search, the network otherwise)")
      ->check(CLI::IsMember({"search", "network"}));
  app.add_flag("--plan-search-base", g_plan_search_base,
               "dqn, one-shot only: each tried action of the rollout is also rolled out with the "
               "drone on the search module; the "
               "cheaper rollout counts");
  app.add_flag("--dqn-among-search", g_among_search,
               "dqn: only drone 0 flies the network, the others the search module of the weights "
               "(MARL-SA round 1's configuration, roundK_drone in lifelong mode; default: every "
               "drone flies it)");
  app.add_option(
         "--others-weights", g_others_weights,
         "dqn, one-shot only: drones 1.. fly this frozen network instead (a later MARL-SA round's "
         "configuration: round k - 1's copy), and the rollout simulates them with it")
      ->excludes("--dqn-among-search");
}

// One-shot weights only: lifelong ones fly in --mode lifelong. Throws naming the file and encoder.
void RefuseLifelongWeights(const std::string& bytes, const std::string& file) {
  const std::string encoder = WeightsEncoderName(bytes, file);
  if (encoder == kLifelongEncoderName) {
    throw std::runtime_error(file + ": a lifelong network (encoder " + encoder +
                             ", skylane-learner --mode lifelong): fly it with skylane-eval "
                             "--mode lifelong --policy dqn --weights " +
                             file);
  }
}

// Drone 0 flies the network, the others its search module.
class DqnAmongSearch : public EpisodePolicies {
 public:
  explicit DqnAmongSearch(std::unique_ptr<DqnPolicy> dqn)
      : dqn_(std::move(dqn)), search_(dqn_->encoder().search()) {}
  Policy* ForDrone(DroneId d) override {
    return d == 0 ? static_cast<Policy*>(dqn_.get()) : &search_;
  }

 private:
  std::unique_ptr<DqnPolicy> dqn_;
  SearchPolicy search_;
};

// Drone 0 flies the network, the others a second frozen network (one shared instance); the
// rollout of drone 0 simulates them with another instance of it.
class DqnAmongOthers : public EpisodePolicies {
 public:
  DqnAmongOthers(std::unique_ptr<DqnPolicy> dqn, std::unique_ptr<DqnPolicy> others,
                 std::unique_ptr<DqnPolicy> model)
      : dqn_(std::move(dqn)), others_(std::move(others)), model_(std::move(model)) {
    dqn_->set_plan_others_model(model_.get());
  }
  Policy* ForDrone(DroneId d) override { return d == 0 ? dqn_.get() : others_.get(); }

 private:
  std::unique_ptr<DqnPolicy> dqn_, others_, model_;
};

std::unique_ptr<EpisodePolicies> MakeDqn(const PolicyContext& ctx) {
  if (g_weights.empty()) throw std::runtime_error("--policy dqn needs --weights FILE");
  const std::string weights = ReadWeightsFile(g_weights);
  RefuseLifelongWeights(weights, g_weights);
  auto dqn = std::make_unique<DqnPolicy>(weights, ctx.paths, g_weights);
  // The rollout models the other drones as what they fly in this run unless --plan-others says
  // otherwise: the search module among search drones, the network for a deployed team of copies
  // (and for --others-weights, whose network the rollout is given). A weights file's own
  // "plan_others" is what skylane-drone uses, where what the others fly is not known.
  PlanConfig plan = dqn->plan();
  if (g_plan_depth >= 0) plan.depth = g_plan_depth;
  plan.others = !g_plan_others.empty() ? ParsePlanOthers(g_plan_others)
                : g_among_search       ? PlanOthers::kSearch
                                       : PlanOthers::kCopies;
  if (g_plan_search_base) plan.search_base = true;
  dqn->set_plan(plan);
  if (g_among_search) return std::make_unique<DqnAmongSearch>(std::move(dqn));
  if (!g_others_weights.empty()) {
    const std::string bytes = ReadWeightsFile(g_others_weights);
    RefuseLifelongWeights(bytes, g_others_weights);
    return std::make_unique<DqnAmongOthers>(
        std::move(dqn), std::make_unique<DqnPolicy>(bytes, ctx.paths, g_others_weights),
        std::make_unique<DqnPolicy>(bytes, ctx.paths, g_others_weights));
  }
  return std::make_unique<SharedPolicy>(std::move(dqn));
}

const bool kRegistered = RegisterPolicy(
    {"dqn",
     "a frozen greedy DQN from --weights FILE (skylane-learner); with --mode lifelong, a "
     "lifelong network (skylane-learner --mode lifelong --method marl-sa) flown through its "
     "lookahead shield",
     AddDqnOptions, MakeDqn});

}  // namespace
}  // namespace skylane::eval
