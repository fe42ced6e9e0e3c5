#include "score.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/core/file_read.h"
#include "common/core/rng.h"
#include "common/core/rules.h"
#include "common/core/world.h"
#include "common/drp/drp_episode.h"
#include "common/drp/drp_map.h"
#include "common/drp/drp_optimal.h"
#include "common/drp/drp_planner.h"
#include "common/drp/drp_rules.h"
#include "common/drp/drp_space_time.h"
#include "common/drp/world_factory.h"
#include "common/learn/dqn_weights.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"
#include "common/train/drp_dqn_policy.h"
#include "recording.h"

namespace skylane::drp {
namespace {

using nlohmann::json;

// A joint policy for one episode: the joint action at each step from the world's state.
class JointPolicy {
 public:
  virtual ~JointPolicy() = default;
  virtual void Begin(const World& world) = 0;
  virtual void Act(const World& world, std::vector<NodeId>* actions) = 0;
};

// The prioritized planner with DRP distance conflicts: plans at the start, then replays.
class PlannerPolicy : public JointPolicy {
 public:
  PlannerPolicy(std::shared_ptr<const DrpPlaces> places, DrpPlannerOptions options)
      : places_(std::move(places)), options_(options) {}
  void Begin(const World& world) override {
    // The plan depends on the task alone: the problem's later episodes reuse it.
    if (planned_ && world.task() == planned_task_) return;
    plan_ = PlanPrioritized(*places_, world.task().starts, world.task().goals, options_);
    planned_ = true;
    planned_task_ = world.task();
    if (plan_.actions.empty()) {
      throw std::runtime_error("planner: no collision-free plan after " +
                               std::to_string(plan_.orders_tried) + " priority orders");
    }
  }
  void Act(const World& world, std::vector<NodeId>* actions) override {
    const int t = world.step();
    for (int i = 0; i < world.NumDrones(); ++i) {
      (*actions)[i] =
          t < static_cast<int>(plan_.actions.size()) ? plan_.actions[t][i] : world.task().goals[i];
    }
  }

 private:
  std::shared_ptr<const DrpPlaces> places_;
  DrpPlannerOptions options_;
  DrpPlan plan_;
  bool planned_ = false;
  Task planned_task_;
};

// The optimal solver: the planner's plan as the incumbent, then conflict-based search, which
// either proves it optimal, finds a cheaper optimal plan, or stops at its budget with a bound.
class OptimalPolicy : public JointPolicy {
 public:
  OptimalPolicy(std::shared_ptr<const DrpPlaces> places, DrpPlannerOptions planner,
                double budget_seconds)
      : places_(std::move(places)), planner_(planner), budget_(budget_seconds) {}
  void Begin(const World& world) override {
    if (planned_ && world.task() == planned_task_) return;
    const auto& starts = world.task().starts;
    const auto& goals = world.task().goals;
    DrpProofOptions o;
    o.time_limit = planner_.time_limit;
    o.cpu_seconds = budget_;
    const DrpProof proof = ProveDrpPlan(*places_, starts, goals,
                                        PlanPrioritized(*places_, starts, goals, planner_), o);
    bound = proof.lower_bound;
    proven = proof.proven;
    plan_ = proof.plan;
    planned_ = true;
    planned_task_ = world.task();
    if (plan_.actions.empty()) throw std::runtime_error("optimal: no collision-free plan found");
  }
  void Act(const World& world, std::vector<NodeId>* actions) override {
    const int t = world.step();
    for (int i = 0; i < world.NumDrones(); ++i) {
      (*actions)[i] =
          t < static_cast<int>(plan_.actions.size()) ? plan_.actions[t][i] : world.task().goals[i];
    }
  }
  int bound = 0;
  bool proven = false;

 private:
  std::shared_ptr<const DrpPlaces> places_;
  DrpPlannerOptions planner_;
  double budget_;
  DrpPlan plan_;
  bool planned_ = false;
  Task planned_task_;
};

// skylane's search module, each drone deciding from its own observation, under DRP rules.
class SearchJoint : public JointPolicy {
 public:
  explicit SearchJoint(std::shared_ptr<const ShortestPaths> paths) {
    SearchConfig config;
    config.vanish_at_goal = false;  // DRP drones stay pinned at their goal
    policy_ = std::make_unique<SearchPolicy>(std::move(paths), config);
  }
  void Begin(const World&) override {}
  void Act(const World& world, std::vector<NodeId>* actions) override {
    for (int i = 0; i < world.NumDrones(); ++i) {
      (*actions)[i] =
          world.drones()[i].Active() ? policy_->Act(Observe(world, i)) : world.task().goals[i];
    }
  }

 private:
  std::unique_ptr<SearchPolicy> policy_;
};

// The deployed MARL-SA team under DRP rules: every drone flies the same network (trained with
// skylane-learner --rules drp) greedily from its own observation, its τ read from the world.
class DqnJoint : public JointPolicy {
 public:
  DqnJoint(std::string bytes, std::string what, std::shared_ptr<const ShortestPaths> paths)
      : bytes_(std::move(bytes)), what_(std::move(what)), paths_(std::move(paths)) {}
  void Begin(const World& world) override {
    if (bound_ == &world && static_cast<int>(team_.size()) == world.NumDrones()) return;
    team_.clear();
    for (int i = 0; i < world.NumDrones(); ++i) {
      team_.push_back(MakeDrpDqnPolicy(bytes_, paths_, &world, what_));
    }
    bound_ = &world;
  }
  void Act(const World& world, std::vector<NodeId>* actions) override {
    for (int i = 0; i < world.NumDrones(); ++i) {
      (*actions)[i] =
          world.drones()[i].Active() ? team_[i]->Act(Observe(world, i)) : world.task().goals[i];
    }
  }

 private:
  std::string bytes_, what_;
  std::shared_ptr<const ShortestPaths> paths_;
  std::vector<std::unique_ptr<DqnPolicy>> team_;
  const World* bound_ = nullptr;
};

// The weights file a problem flies with: --weights itself, or from a folder MAP-DRONESd.weights,
// else MAP.weights.
std::string WeightsPathFor(const std::string& weights, const Problem& p) {
  namespace fs = std::filesystem;
  if (weights.empty()) throw std::runtime_error("--policy dqn needs --weights FILE or DIR");
  if (!fs::is_directory(weights)) return weights;
  const fs::path dir(weights);
  const fs::path exact = dir / (p.map + "-" + std::to_string(p.starts.size()) + "d.weights");
  if (fs::exists(exact)) return exact.string();
  const fs::path per_map = dir / (p.map + ".weights");
  if (fs::exists(per_map)) return per_map.string();
  throw std::runtime_error("--weights " + weights + ": problem " + std::to_string(p.id) +
                           " needs " + exact.string() + " or " + per_map.string());
}

// Uniformly random available actions (the reference's random baseline).
class RandomJoint : public JointPolicy {
 public:
  explicit RandomJoint(uint64_t seed) : rng_(seed) {}
  void Begin(const World&) override {}
  void Act(const World& world, std::vector<NodeId>* actions) override {
    for (int i = 0; i < world.NumDrones(); ++i) {
      LegalActions(world, i, &legal_);
      (*actions)[i] = legal_[rng_.Uniform(legal_.size())];
    }
  }

 private:
  Rng rng_;
  std::vector<NodeId> legal_;
};

}  // namespace

std::vector<Problem> ReadProblems(const std::string& path) {
  const std::string text = ReadRegularFile(path, kMaxDrpFileBytes, "problems file");
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  if (!j.contains("instances") || !j["instances"].is_array()) {
    throw std::runtime_error(path + ": expected an \"instances\" array");
  }
  std::vector<Problem> out;
  for (size_t k = 0; k < j["instances"].size(); ++k) {
    const json& p = j["instances"][k];
    const std::string where = path + ": instances[" + std::to_string(k) + "]";
    try {
      Problem pr;
      pr.id = p.at("id").get<int>();
      pr.map = p.at("map").get<std::string>();
      pr.starts = NodeIds(p.at("start"), where + ".start");
      pr.goals = NodeIds(p.at("goal"), where + ".goal");
      const int drones = p.at("drones").get<int>();
      if (drones != static_cast<int>(pr.starts.size()) || pr.starts.size() != pr.goals.size()) {
        throw std::runtime_error(where + ": drones " + std::to_string(drones) + " but " +
                                 std::to_string(pr.starts.size()) + " starts and " +
                                 std::to_string(pr.goals.size()) + " goals");
      }
      out.push_back(std::move(pr));
    } catch (const json::exception& e) {
      throw std::runtime_error(where + ": " + e.what());
    }
  }
  return out;
}

Score RunScore(const std::vector<Problem>& problems, const ScoreOptions& options) {
  struct MapData {
    Map map;
    std::shared_ptr<const DrpFlights> flights;
    std::shared_ptr<const DrpPlaces> places;
    std::shared_ptr<const ShortestPaths> paths;
  };
  std::map<std::string, MapData> maps;
  const DrpConfig drp;  // the challenge: speed 5, terminated, the default rewards, 100 steps
  Score score;
  Rng seeds(options.seed);
  for (const Problem& p : problems) {
    auto it = maps.find(p.map);
    if (it == maps.end()) {
      MapData m;
      m.map = LoadDrpMapNamed(options.maps_dir, p.map, drp.speed);
      m.flights = std::make_shared<DrpFlights>(m.map.graph, drp.speed);
      m.places = std::make_shared<DrpPlaces>(*m.flights);
      m.paths = std::make_shared<ShortestPaths>(m.map.graph);
      it = maps.emplace(p.map, std::move(m)).first;
    }
    const MapData& m = it->second;
    std::unique_ptr<JointPolicy> policy;
    OptimalPolicy* optimal = nullptr;
    DrpPlannerOptions po;
    po.time_limit = drp.time_limit;
    po.max_orders = options.planner_orders;
    po.lns_iterations = options.planner_iterations;
    po.lns_temperature = options.planner_temperature;
    po.time_budget_seconds = options.time_budget_seconds;
    po.seed = options.seed;
    if (options.policy == "planner") {
      policy = std::make_unique<PlannerPolicy>(m.places, po);
    } else if (options.policy == "optimal") {
      auto o = std::make_unique<OptimalPolicy>(m.places, po, options.optimal_budget_seconds);
      optimal = o.get();
      policy = std::move(o);
    } else if (options.policy == "search") {
      policy = std::make_unique<SearchJoint>(m.paths);
    } else if (options.policy == "random") {
      policy = std::make_unique<RandomJoint>(seeds.Next());
    } else if (options.policy == "dqn") {
      const std::string path = WeightsPathFor(options.weights, p);
      policy = std::make_unique<DqnJoint>(ReadWeightsFile(path), path, m.paths);
    } else {
      throw std::runtime_error("unknown policy '" + options.policy +
                               "' (expected planner, optimal, search, random or dqn)");
    }
    WorldConfig config;
    config.rules = RuleSetKind::kDrp;
    config.max_steps = drp.time_limit;
    World world = MakeWorld(m.map.graph, config, drp);
    ProblemScore ps;
    ps.problem = p;
    ps.lower_bound = DrpLowerBound(*m.flights, p.starts, p.goals);
    const int n = static_cast<int>(p.starts.size());
    std::vector<NodeId> actions(n);
    for (int e = 0; e < options.episodes; ++e) {
      const auto t0 = std::chrono::steady_clock::now();
      world.Reset(Task{p.starts, p.goals});
      policy->Begin(world);
      std::vector<int> goal_step(n, 0);
      while (!world.done()) {
        policy->Act(world, &actions);
        if (e == 0) ps.actions.push_back(actions);
        world.Step(actions);
      }
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const DrpEpisode& drp_episode = *DrpEpisodeOf(world);
      int cost = 0, on_goal = 0;
      double distance = 0;
      for (int i = 0; i < drp_episode.NumDrones(); ++i) {
        const DrpDrone& d = drp_episode.drones()[i];
        cost += d.arrival_step > 0 ? d.arrival_step : drp.time_limit;
        // The reference scorer: get_pos_list() says type "n" at the goal (a drone that rounding
        // landed on its goal without arriving is on the edge there).
        const DrpPlace place = drp_episode.Place(i);
        on_goal += !place.on_edge && place.node == d.goal ? 1 : 0;
        distance += d.distance;
      }
      // Sums here, means below (as the reference scorer divides once).
      ps.runtime += seconds;
      ps.distance += distance;
      ps.time_step += drp_episode.step();
      ps.goal_rate += static_cast<double>(on_goal) / n;
      ps.goal_count += on_goal == n ? 1 : 0;
      ps.subtotal_cost += cost;
      ps.collision_episodes += drp_episode.collisions() > 0 ? 1 : 0;
    }
    for (double* mean :
         {&ps.runtime, &ps.distance, &ps.time_step, &ps.goal_rate, &ps.subtotal_cost}) {
      *mean /= options.episodes;
    }
    if (optimal != nullptr) {
      ps.optimum_bound = optimal->bound;
      ps.proven = optimal->proven;
      score.optimum_bound = std::max(0, score.optimum_bound) + ps.optimum_bound;
      score.proven += ps.proven ? 1 : 0;
    }
    score.final_cost += ps.subtotal_cost;
    score.lower_bound += ps.lower_bound;
    score.problems.push_back(std::move(ps));
  }
  return score;
}

}  // namespace skylane::drp
