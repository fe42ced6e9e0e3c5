#include "lifelong_learner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/core/rng.h"
#include "common/core/stats.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/features/lifelong_encoder.h"
#include "common/learn/dqn_weights.h"
#include "common/learn/lifelong_dqn_policy.h"
#include "common/learn/lifelong_shield.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/policy/policy.h"
#include "lifelong_stopped.h"
#include "lifelong_tally.h"

namespace skylane {

namespace {

enum class Seat : uint8_t { kFleet, kLearner, kCopy, kRandom };

// One evaluation configuration's (or one training episode's) figures, summed over episodes.
struct Figures : LifelongTally {
  int64_t seat_deliveries = 0;   // by the drones not on the fleet rule
  int64_t seat_drone_steps = 0;  // their steps, summed
  int64_t drone0_deliveries = 0;
  int64_t decisions = 0, deviations = 0, refused = 0;
  int64_t fleet_cost_steps = 0;  // the fleet term: others' extra standing steps, summed
  double loss_sum = 0;
  int64_t updates = 0;
  std::vector<int64_t> episode_deliveries;  // per episode added, in order

  void Add(const World& world) {
    episode_deliveries.push_back(LifelongOf(world)->stats().delivered);
    LifelongTally::Add(world);
  }
  nlohmann::json Json() const {
    nlohmann::json j = LifelongTally::Json();
    j.update({{"deliveries_per_drone_per_1000_steps",
               drone_steps > 0 ? 1000.0 * delivered / drone_steps : 0.0},
              {"seat_deliveries", seat_deliveries},
              {"seat_deliveries_per_drone_per_1000_steps",
               seat_drone_steps > 0 ? 1000.0 * seat_deliveries / seat_drone_steps : 0.0},
              {"drone0_deliveries", drone0_deliveries},
              {"decisions", decisions},
              {"deviations", deviations},
              {"shield_refused", refused},
              {"fleet_cost_steps", fleet_cost_steps},
              {"episode_deliveries", episode_deliveries}});
    return j;
  }
};

// A learner's transition being built: from a decision point to the next one (or a delivery).
struct Pending {
  bool open = false;
  SparseVector state;
  int action = 0;
  double reward = 0;
  double discount = 1;
};

// Flies lifelong episodes with a seat per drone: the fleet rule, the learner (ε-greedy, trained),
// a frozen copy (greedy) or random legal moves. Learned and random moves that leave the fleet
// rule's choice are taken only when the shield finds no collision in the world stepped ahead.
class LifelongFleet {
 public:
  LifelongFleet(std::shared_ptr<const ShortestPaths> paths, const LifelongLearnerOptions& o)
      : paths_(paths),
        o_(o),
        policy_(paths, o.hops, o.search, o.shield_horizon),
        lookahead_(
            paths,
            [&] {
              SearchConfig sc = o.search;
              sc.vanish_at_goal = false;
              return sc;
            }(),
            policy_.shield_horizon()),
        sim_(paths->graph_ptr()) {}

  const LifelongEncoder& encoder() const { return policy_.encoder(); }
  int shield_horizon() const { return policy_.shield_horizon(); }

  // Flies one episode of `world` (already Reset). `learner`: trained when `train`; `copy`: the
  // frozen network of kCopy seats; `eps(step)`: the learner's ε at a step.
  void Fly(World* world, const std::vector<Seat>& seats, Dqn* learner, const Dqn* copy, bool train,
           const std::function<double(int)>& eps, Rng* rng, Figures* fig) {
    const int n = world->NumDrones();
    const LifelongRules& rules = *LifelongOf(*world);
    std::vector<NodeId> actions(n), let(n, kNoNode);  // let: the deviations let through
    std::vector<Pending> pending(n);
    std::vector<int> remaining(n, 0);
    std::vector<MlpScalar> q;
    int64_t transitions = 0;
    policy_.Begin(n);
    while (!world->done()) {
      if (o_.stop_requested && o_.stop_requested()) {
        throw LifelongStopped{"step " + std::to_string(world->step())};
      }
      policy_.Observe(*world);
      actions = policy_.predicted();
      std::fill(let.begin(), let.end(), kNoNode);
      for (DroneId i = 0; i < n; ++i) {
        const DroneState& d = world->drones()[i];
        if (seats[i] == Seat::kLearner)
          remaining[i] = RemainingOrderSteps(*paths_, d, View(rules, i));
        if (seats[i] == Seat::kFleet || !policy_.Encode(*world, i)) continue;
        const std::vector<int>& valid = policy_.valid();
        ++fig->decisions;
        int slot = -1;
        if (seats[i] == Seat::kRandom) {
          slot = valid[rng->Uniform(valid.size())];
        } else {
          const Dqn& net = seats[i] == Seat::kLearner ? *learner : *copy;
          net.QValues(policy_.tau(), &q);
          if (o_.deviation_margin > 0) {  // leave the fleet rule's move by more than the margin
            const NodeId rule_move = policy_.predicted()[i];
            for (int s : valid) {
              if (policy_.slot_nodes()[s] != rule_move)
                q[s] -= static_cast<MlpScalar>(o_.deviation_margin);
            }
          }
          if (seats[i] == Seat::kLearner && train && rng->UniformReal() < eps(world->step())) {
            slot = valid[rng->Uniform(valid.size())];
          } else {
            slot = ArgmaxQ(q, valid);
          }
        }
        // The shield: a move other than the fleet rule's is tried in the world stepped ahead.
        const LifelongMove m =
            policy_.Shield(*world, i, slot, seats[i] == Seat::kRandom ? nullptr : &q);
        fig->refused += m.refused;
        actions[i] = m.node;
        if (m.deviates) ++fig->deviations;
        if (m.deviates) let[i] = m.node;
        if (seats[i] == Seat::kLearner && train) {
          // The fleet term: what the move costs the others against the fleet rule's move.
          double fleet_term = 0;
          if (o_.fleet_cost > 0 && m.deviates) {
            const int64_t with_move = OthersStill(*world, let, i);
            let[i] = kNoNode;
            const int64_t without = OthersStill(*world, let, i);
            let[i] = m.node;
            fig->fleet_cost_steps += with_move - without;
            fleet_term = -o_.fleet_cost * o_.step_cost * static_cast<double>(with_move - without);
          }
          Pending& p = pending[i];
          if (p.open) Finish(learner, &p, false, &transitions, fig);  // next = this state
          p.open = true;
          p.state = policy_.tau();
          p.action = m.slot;
          p.reward = fleet_term;
          p.discount = 1;
        }
      }
      world->Step(actions);
      for (const OrderEvent& e : rules.events()) {
        if (e.kind != OrderEvent::Kind::kDelivered) continue;
        if (seats[e.drone] != Seat::kFleet) ++fig->seat_deliveries;
        if (e.drone == 0) ++fig->drone0_deliveries;
      }
      if (!train) continue;
      for (DroneId i = 0; i < n; ++i) {
        if (seats[i] != Seat::kLearner || !pending[i].open) continue;
        Pending& p = pending[i];
        bool delivered = false;
        for (const OrderEvent& e : rules.events()) {
          if (e.drone == i && e.kind == OrderEvent::Kind::kDelivered) delivered = true;
        }
        const double gamma = o_.dqn.gamma;
        if (delivered) {
          p.reward += p.discount * (o_.step_cost * (remaining[i] - 1) + o_.delivery_reward);
          Finish(learner, &p, true, &transitions, fig);
        } else {
          const int now = RemainingOrderSteps(*paths_, world->drones()[i], View(rules, i));
          p.reward += p.discount * o_.step_cost * ((remaining[i] - now) - 1);
          p.discount *= gamma;
        }
      }
    }
    for (Pending& p : pending) p.open = false;  // the horizon: not terminal, not kept
    for (DroneId i = 0; i < n; ++i) {
      if (seats[i] != Seat::kFleet) fig->seat_drone_steps += world->step();
    }
  }

 private:
  // Steps the drones other than `self` stand still at a node with an order in `world` stepped
  // once with `let` (kNoNode: that drone's fleet-rule move) and then with every drone on the
  // fleet rule, over the shield's horizon.
  int64_t OthersStill(const World& world, const std::vector<NodeId>& let, DroneId self) {
    const std::vector<NodeId>& rule = policy_.predicted();
    sim_ = world;
    joint_.resize(rule.size());
    for (size_t j = 0; j < rule.size(); ++j) joint_[j] = let[j] != kNoNode ? let[j] : rule[j];
    int64_t still = 0;
    for (int t = 0; t < lookahead_.horizon() && !sim_.done(); ++t) {
      if (t > 0) lookahead_.RuleActions(sim_, &joint_);
      before_.resize(sim_.NumDrones());
      for (DroneId j = 0; j < sim_.NumDrones(); ++j) before_[j] = sim_.drones()[j].pos;
      sim_.Step(joint_);
      const LifelongRules& r = *LifelongOf(sim_);
      for (DroneId j = 0; j < sim_.NumDrones(); ++j) {
        const Position& now = sim_.drones()[j].pos;
        if (j != self && !now.OnEdge() && now == before_[j] && r.order_of(j) >= 0) ++still;
      }
    }
    return still;
  }
  static LifelongOrderView View(const LifelongRules& rules, DroneId i) {
    LifelongOrderView v;
    if (rules.phase(i) == OrderPhase::kToPickup) {
      v.after_target = rules.orders()[rules.order_of(i)].dropoff;
    }
    return v;
  }
  // Closes the learner's transition: terminal (a delivery), or bootstrapped from the state just
  // encoded (the policy's tau(), with its valid slots).
  void Finish(Dqn* learner, Pending* p, bool terminal, int64_t* transitions, Figures* fig) {
    Transition t;
    t.state = std::move(p->state);
    t.action = p->action;
    t.reward = static_cast<float>(p->reward);
    t.discount = terminal ? 0.0f : static_cast<float>(p->discount);
    if (terminal) {
      t.next = t.state;  // not read: no bootstrap
    } else {
      t.next = policy_.tau();
      for (int s = 0; s < policy_.encoder().slots(); ++s) {
        if (policy_.slot_nodes()[s] != kNoNode) t.next_valid.push_back(s);
      }
    }
    learner->Remember(t);
    p->open = false;
    if (++*transitions % std::max(1, o_.train_every) == 0) {
      const double loss = learner->Update();
      if (loss >= 0) {
        fig->loss_sum += loss;
        ++fig->updates;
      }
    }
  }

  std::shared_ptr<const ShortestPaths> paths_;
  LifelongLearnerOptions o_;
  LifelongDqnPolicy policy_;  // the encoder, the shield and the inputs that count steps
  LifelongShield lookahead_;  // the fleet term's: its rule actions and horizon
  World sim_;
  std::vector<NodeId> joint_;
  std::vector<Position> before_;
};

std::string Metadata(const LifelongLearnerOptions& o, const LifelongEncoder& enc, int nodes) {
  nlohmann::json m{{"encoder", "lifelong-v1"},
                   {"num_nodes", nodes},
                   {"input_size", enc.size()},
                   {"slots", enc.slots()},
                   {"hops", enc.hops()},
                   {"search_rule", ToString(o.search.rule)},
                   {"input_skip", o.dqn.input_skip},
                   {"skip_offset", enc.hint_offset()},
                   {"shield_lookahead", o.shield_horizon},
                   {"deviation_margin", o.deviation_margin},
                   {"step_cost", o.step_cost},
                   {"delivery_reward", o.delivery_reward}};
  return m.dump();
}

}  // namespace

nlohmann::json TrainLifelongMarlSa(std::shared_ptr<const ShortestPaths> paths,
                                   const LifelongLearnerOptions& options,
                                   const std::filesystem::path& out_dir) {
  const LifelongLearnerOptions& o = options;
  if (o.drones < 1 || o.rounds < 1 || o.episodes_per_round < 1 || o.train_horizon < 1 ||
      o.horizon < 1) {
    throw std::invalid_argument(
        "lifelong_learner: TrainLifelongMarlSa: drones, rounds, episodes per round, train "
        "horizon and horizon must be > 0, got " +
        std::to_string(o.drones) + ", " + std::to_string(o.rounds) + ", " +
        std::to_string(o.episodes_per_round) + ", " + std::to_string(o.train_horizon) + ", " +
        std::to_string(o.horizon));
  }
  if (o.team_share < 0 || o.team_share > 1) {
    throw std::invalid_argument("lifelong_learner: --team-share must be in [0, 1], got " +
                                std::to_string(o.team_share));
  }
  const int nodes = paths->graph().NumNodes();
  LifelongFleet fleet(paths, o);
  const LifelongEncoder& enc = fleet.encoder();
  DqnConfig dc = o.dqn;
  dc.skip_offset = enc.hint_offset();
  dc.action_mask = true;
  Dqn learner(enc.size(), enc.slots(), dc);
  spdlog::info(
      "lifelong marl-sa: input {} ({} slots x {} + {} hint + {}), {} actions, hidden {}, "
      "shield lookahead {} steps, skip {}",
      enc.size(), enc.slots(), LifelongEncoder::kSlotFeatures, enc.slots(),
      LifelongEncoder::kGlobalFeatures, enc.slots(), nlohmann::json(dc.hidden).dump(),
      fleet.shield_horizon(), dc.input_skip);

  const auto make_world = [&](uint64_t seed, int64_t k, int horizon) {
    WorldConfig wc = o.world;
    wc.vanish_at_goal = false;
    wc.max_steps = horizon;
    LifelongConfig lc;
    lc.stream.rate_per_1000_steps = o.order_rate;
    lc.stream.seed = MixSeed(seed, static_cast<uint64_t>(k));
    World w = MakeLifelongWorld(paths, wc, lc);
    w.Reset(GenerateTask(nodes, o.drones, seed, static_cast<int>(k)));
    return w;
  };
  // Seats: drone 0 is `first`; of the others, the lowest team_share of them fly `rest`.
  const auto seats_of = [&](Seat first, Seat rest) {
    std::vector<Seat> s(o.drones, Seat::kFleet);
    s[0] = first;
    const int copies = static_cast<int>(std::lround(o.team_share * (o.drones - 1)));
    for (int i = 1; i <= copies; ++i) s[i] = rest;
    return s;
  };

  Rng rng(MixSeed(o.seed, 0x6c6c6d61));
  Dqn copy(enc.size(), enc.slots(), dc);
  nlohmann::json training = nlohmann::json::array();
  std::vector<std::string> round_weights;
  const auto t0 = std::chrono::steady_clock::now();
  for (int round = 1; round <= o.rounds; ++round) {
    if (round > 1) {
      copy.mutable_net() = learner.net();
      learner.ClearMemory();  // its environment changed: the others fly the copy now
    }
    const std::vector<Seat> seats =
        round == 1 ? seats_of(Seat::kLearner, Seat::kFleet) : seats_of(Seat::kLearner, Seat::kCopy);
    const double eps0 = round == 1 ? o.eps_first : o.eps_later;
    for (int k = 0; k < o.episodes_per_round; ++k) {
      const int64_t g = static_cast<int64_t>(round - 1) * o.episodes_per_round + k;
      World w = make_world(o.seed, g, o.train_horizon);
      const auto eps = [&](int step) {
        const double progress = (k + static_cast<double>(step) / o.train_horizon) /
                                std::max(1e-9, o.eps_decay_fraction * o.episodes_per_round);
        return eps0 + (o.eps_end - eps0) * std::min(1.0, progress);
      };
      Figures f;
      try {
        fleet.Fly(&w, seats, &learner, &copy, true, eps, &rng, &f);
      } catch (LifelongStopped& stop) {
        stop.where = "round " + std::to_string(round) + "/" + std::to_string(o.rounds) +
                     ", training episode " + std::to_string(k + 1) + "/" +
                     std::to_string(o.episodes_per_round) + ", " + stop.where;
        throw;
      }
      f.Add(w);
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      nlohmann::json row = f.Json();
      row["round"] = round;
      row["episode"] = g;
      row["epsilon_end"] = eps(o.train_horizon);
      row["mean_loss"] = f.updates > 0 ? f.loss_sum / f.updates : 0.0;
      row["seconds"] = secs;
      spdlog::info(
          "lifelong marl-sa round {}/{} episode {}/{}: fleet {:.1f} deliveries per 1,000 steps, "
          "learned drones {} deliveries, {} decisions, {} deviations, {} refused by the shield, "
          "collisions {}, loss {:.4f}, {:.0f} s",
          round, o.rounds, k + 1, o.episodes_per_round,
          row["deliveries_per_1000_steps"].get<double>(), f.seat_deliveries, f.decisions,
          f.deviations, f.refused, f.collisions, row["mean_loss"].get<double>(), secs);
      training.push_back(row);
    }
    const std::string bytes = SerializeNetwork(learner.net(), Metadata(o, enc, nodes));
    const std::string name = "marl-sa.round" + std::to_string(round) + ".weights";
    WriteFileAtomically((out_dir / name).string(), bytes);
    round_weights.push_back(bytes);
  }
  const double train_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WriteFileAtomically((out_dir / "marl-sa.weights").string(), round_weights.back());

  // Evaluation on held-back episodes (eval_seed), every configuration on the same episodes.
  const auto evaluate = [&](const std::string& row, const std::vector<Seat>& seats,
                            const Dqn* net) {
    Figures f;
    Rng eval_rng(MixSeed(o.eval_seed, 0x72616e64));
    for (int k = 0; k < o.eval_episodes; ++k) {
      World w = make_world(o.eval_seed, k, o.horizon);
      Dqn* none = nullptr;
      try {
        fleet.Fly(
            &w, seats, none, net, false, [](int) { return 0.0; }, &eval_rng, &f);
      } catch (LifelongStopped& stop) {
        stop.where = "evaluation of " + row + ", episode " + std::to_string(k + 1) + "/" +
                     std::to_string(o.eval_episodes) + ", " + stop.where;
        throw;
      }
      f.Add(w);
    }
    return f.Json();
  };
  spdlog::info("lifelong marl-sa: evaluating on {} held-back episodes of {} steps", o.eval_episodes,
               o.horizon);
  nlohmann::json eval = nlohmann::json::object();
  const auto t1 = std::chrono::steady_clock::now();
  eval["fleet"] = evaluate("fleet", std::vector<Seat>(o.drones, Seat::kFleet), nullptr);
  if (o.eval_random)
    eval["random_drone"] = evaluate("random_drone", seats_of(Seat::kRandom, Seat::kFleet), nullptr);
  for (int round = o.eval_last_round_only ? o.rounds : 1; round <= o.rounds; ++round) {
    Dqn net(enc.size(), enc.slots(), dc);
    std::string meta;
    net.mutable_net() = DeserializeNetwork(round_weights[round - 1], &meta, "round weights");
    const std::string r = "round" + std::to_string(round);
    eval[r + "_drone"] = evaluate(r + "_drone", seats_of(Seat::kCopy, Seat::kFleet), &net);
    eval[r + "_team"] = evaluate(r + "_team", seats_of(Seat::kCopy, Seat::kCopy), &net);
    spdlog::info(
        "lifelong marl-sa eval {}: fleet rule {:.2f}, one learned drone {:.2f} (its own {} "
        "against the fleet rule's drone-0 share), team {:.2f} deliveries per 1,000 steps; "
        "collisions {} / {}",
        r, eval["fleet"]["deliveries_per_1000_steps"].get<double>(),
        eval[r + "_drone"]["deliveries_per_1000_steps"].get<double>(),
        eval[r + "_drone"]["seat_deliveries"].get<int64_t>(),
        eval[r + "_team"]["deliveries_per_1000_steps"].get<double>(),
        eval[r + "_drone"]["collisions"].get<int64_t>(),
        eval[r + "_team"]["collisions"].get<int64_t>());
  }
  // Against the fleet rule on the same episodes: the ratio of deliveries, and the standard error
  // of the mean per-episode difference over the fleet rule's mean (paired).
  const std::vector<int64_t> base = eval["fleet"]["episode_deliveries"].get<std::vector<int64_t>>();
  for (auto& [name, row] : eval.items()) {
    if (name == "fleet") continue;
    const std::vector<int64_t> mine = row["episode_deliveries"].get<std::vector<int64_t>>();
    const int k = static_cast<int>(base.size());
    double base_sum = 0, diff_sum = 0, diff_sq = 0;
    for (int e = 0; e < k; ++e) {
      base_sum += static_cast<double>(base[e]);
      diff_sum += static_cast<double>(mine[e] - base[e]);
    }
    const double diff_mean = k > 0 ? diff_sum / k : 0.0;
    for (int e = 0; e < k; ++e) {
      const double d = static_cast<double>(mine[e] - base[e]) - diff_mean;
      diff_sq += d * d;
    }
    row["x_fleet"] = base_sum > 0 ? (base_sum + diff_sum) / base_sum : 0.0;
    row["x_fleet_paired_se"] =
        k > 1 && base_sum > 0 ? std::sqrt(diff_sq / (k - 1) / k) / (base_sum / k) : 0.0;
  }
  const double eval_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  return {{"mode", "lifelong"},
          {"method", "marl-sa"},
          {"drones", o.drones},
          {"rounds", o.rounds},
          {"episodes_per_round", o.episodes_per_round},
          {"train_horizon", o.train_horizon},
          {"horizon", o.horizon},
          {"order_rate_per_1000_steps", o.order_rate},
          {"seed", o.seed},
          {"eval_seed", o.eval_seed},
          {"eval_episodes", o.eval_episodes},
          {"search_rule", ToString(o.search.rule)},
          {"team_share", o.team_share},
          {"input_size", enc.size()},
          {"slots", enc.slots()},
          {"hops", enc.hops()},
          {"shield_lookahead", fleet.shield_horizon()},
          {"input_skip", dc.input_skip},
          {"step_cost", o.step_cost},
          {"fleet_cost", o.fleet_cost},
          {"deviation_margin", o.deviation_margin},
          {"hidden", dc.hidden},
          {"train_seconds", train_seconds},
          {"eval_seconds", eval_seconds},
          {"training", training},
          {"eval", eval}};
}

}  // namespace skylane
