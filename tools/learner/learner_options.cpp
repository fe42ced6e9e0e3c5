#include "learner_options.h"

#include <CLI/CLI.hpp>
#include <sstream>
#include <stdexcept>

#include "common/learn/shield_simulation.h"
#include "common/policy/rollout_policy.h"
#include "common/policy/search_policy.h"
#include "common/train/distil_source.h"
#include "common/train/train_method.h"
#include "common/train/trainer_presets.h"

namespace skylane::learner {

std::optional<LearnerOptions> ParseLearnerOptions(int argc, char** argv, int* exit_code) {
  CLI::App app{"skylane-learner: MARL-SA training (paper §4.3) and its baselines"};

  LearnerOptions o;
  o.trainer = LearnerDefaults();
  TrainerConfig& tc = o.trainer;
  std::string methods_arg = "marl-sa";
  bool no_target = false;
  std::string mask = "unblocked", search_rule = kDefaultSearchRuleName;
  std::vector<int> hidden;
  double lr = 1e-3;

  app.add_option("--map", o.map, "Map file, or a shipped map name (near-grid9, aoba18, ...)");
  std::string rules = "skylane";
  app.add_option("--rules", rules,
                 "skylane (default) or drp: the DRP environment's rules, --map a maps/drp folder "
                 "(map_3x3, map_aoba01, map_shibuya, ...) or a map_NAME/ path, --local only "
                 "(docs/DRP.md, \"MARL-SA under DRP rules\")")
      ->check(CLI::IsMember({"skylane", "drp"}));
  app.add_option("--drones", tc.drones, "Drones per episode (paper: 3)")
      ->check(CLI::PositiveNumber);
  app.add_option("--rounds", tc.rounds, "MARL-SA rounds (paper: 3)")->check(CLI::PositiveNumber);
  app.add_option("--episodes-per-round", tc.episodes_per_round,
                 "Training episodes per round (paper: 30000)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", tc.seed, "Seed: training task k is (seed, k); networks from it too");
  app.add_option("--method", methods_arg,
                 "marl-sa | independent | shared | search, or a comma list, or 'all'");
  std::string mode = "oneshot";
  app.add_option("--mode", mode,
                 "oneshot (default) or lifelong: orders keep arriving (docs/LIFELONG.md); lifelong "
                 "flies the search baseline (--local --method search) or trains MARL-SA among "
                 "fleet-rule drones (--local --method marl-sa)")
      ->check(CLI::IsMember({"oneshot", "lifelong"}));
  app.add_option("--horizon", o.horizon, "lifelong: steps per episode")->check(CLI::PositiveNumber);
  app.add_option("--order-rate", o.order_rate,
                 "lifelong: mean order arrivals per 1,000 steps (a seeded Poisson stream)")
      ->check(CLI::PositiveNumber);
  app.add_option("--train-horizon", o.train_horizon,
                 "lifelong marl-sa: steps per training episode (--horizon: per evaluation one)")
      ->check(CLI::PositiveNumber);
  app.add_option("--step-cost", o.step_cost,
                 "lifelong marl-sa: the learner's cost per wasted step (a delivery is worth 1)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--team-share", o.team_share,
                 "lifelong marl-sa: share of the other drones flying the frozen copy in rounds "
                 "2.. and in the team evaluation (the rest fly the fleet rule)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--hops", o.hops, "lifelong marl-sa: radius of the input's neighbourhood")
      ->check(CLI::Range(0, 8));
  app.add_option("--fleet-cost", o.fleet_cost,
                 "lifelong marl-sa: the learner's move off the fleet rule also costs W x step "
                 "cost per step the other drones stand still more over the shield's lookahead "
                 "than with the fleet rule's move (0: off)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--deviation-margin", o.deviation_margin,
                 "lifelong marl-sa: a greedy learned move leaves the fleet rule's only when its Q "
                 "is more than M above the fleet rule's move's (0: off)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--eval-last-round", o.eval_last_round,
               "lifelong marl-sa: evaluate the fleet rule, the random drone and the last round's "
               "drone and team only");
  app.add_flag("--local", o.local,
               "Run the world in process (otherwise connect to skylane-server)");
  app.add_option("--server", o.servers,
                 "skylane-server address HOST:PORT (networked mode); repeat it with --rooms to "
                 "spread the rooms over several servers")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--room", o.room,
                 "Room on the server (networked mode); with --rooms the prefix of the rooms' "
                 "names, PREFIX-0 .. PREFIX-(N-1)");
  app.add_option("--rooms", o.rooms,
                 "Networked: fly N rooms at once, round-robin over the --server addresses, one "
                 "replay memory; each room is joined, or created with its own seed (room 0: "
                 "--seed); its other drones are skylane-drone processes (docs/SCALE_OUT.md)")
      ->check(CLI::PositiveNumber);
  app.add_option(
         "--step-timeout-ms", o.step_timeout_ms,
         "Networked mode: once the room has started, when the server sends nothing for this "
         "long while the learner waits for a step (or takes none of what it sends), log it and "
         "exit 1 (0 = wait for ever)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out", o.out_dir, "Output folder: METHOD.csv, METHOD.weights, summary.json");
  app.add_option("--eval-episodes", o.eval_episodes, "Greedy evaluation episodes (held back)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--eval-seed", o.eval_seed,
                 "Seed of the evaluation tasks (0 = derived from --seed)");
  app.add_option("--checkpoint-every", o.checkpoint_every,
                 "Checkpoint every N episodes (0 = rounds only)");
  app.add_flag("--resume", o.resume, "Continue from OUT/METHOD.ckpt when it exists");
  app.add_option("--record-every", o.record_every,
                 "Record every N-th training episode (0, N, 2N, ...) into OUT/METHOD.replay.jsonl "
                 "(skylane.replay.v1, docs/REPLAY.md; needs --local; default 0 = off)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag(
      "--paper", o.paper,
      "The paper's DQN variant: γ=0.9 per transition, no target network, no masking, no hint or "
      "skip, plain team reward");
  bool taught = false;
  app.add_flag("--taught", taught,
               "The taught learner (docs/LEARNING.md): the best response teaches every episode "
               "of every round, demonstrations kept, and the shield it needs; the same as "
               "--teacher best-response --teacher-episodes E --teacher-every-round "
               "--demo-capacity 200000 --demo-weight 10 --mask neighbors --hidden 128 128 "
               "--shield-lookahead-auto (each of them given explicitly wins)")
      ->excludes("--paper");
  app.add_option("--hidden", hidden, "Hidden layer sizes (default: one layer of |V|)");
  app.add_option("--lr", lr, "Adam learning rate");
  app.add_option("--gamma", tc.dqn.gamma, "Discount per step (paper: 0.9 per transition)");
  app.add_option("--batch", tc.dqn.batch_size, "Minibatch size")->check(CLI::PositiveNumber);
  app.add_option("--replay", tc.dqn.replay_capacity, "Replay memory capacity")
      ->check(CLI::PositiveNumber);
  app.add_option("--learn-starts", tc.dqn.learn_starts, "Transitions before the first update");
  app.add_option("--target-sync", tc.dqn.target_sync, "Updates between target-network syncs");
  app.add_flag("--no-target", no_target, "No target network (bootstrap from the online net)");
  app.add_flag("--double", tc.dqn.double_dqn, "Double DQN");
  app.add_option("--mask", mask, "Action mask: none | neighbors | unblocked");
  bool no_hint = false, skip_in_q = false;
  app.add_flag("--skip-in-q", skip_in_q,
               "The skip is part of Q (learning unlearns it) instead of a policy bias only");
  app.add_flag("--no-search-hint", no_hint, "τ without the search module's decision block");
  app.add_option(
      "--input-skip", tc.dqn.input_skip,
      "Q = MLP + s*hint (or s*(coll(V)+1) without the hint): start at the search module");
  app.add_option("--reward-scale", tc.reward_scale, "Learning reward scale (0 = automatic)");
  app.add_option("--collision-penalty", tc.collision_penalty, "Extra cost per collision");
  bool per_decision = false;
  app.add_flag("--discount-per-decision", per_decision,
               "Discount gamma per decision (default: gamma^k over a k-step transition)");
  app.add_option("--eps-start", tc.eps_start_first, "Initial epsilon of MARL-SA round 1");
  app.add_option("--eps-baselines", tc.eps_start_baselines,
                 "Initial epsilon of independent/shared");
  app.add_flag("--baseline-skip", tc.baseline_skip, "Give independent/shared the skip prior too");
  app.add_option("--eps-later", tc.eps_start_later, "Initial epsilon of rounds 2..");
  app.add_option("--eps-end", tc.eps_end, "Final epsilon");
  app.add_option("--eps-decay", tc.eps_decay_fraction,
                 "Fraction of a round over which epsilon decays");
  app.add_option("--updates-per-transition", tc.updates_per_transition,
                 "Minibatch updates per transition");
  app.add_flag("--shield", tc.shield,
               "Frozen DQN copies (and the evaluation) leave the search module's choice only "
               "where no other drone is at, flying to, or predicted to enter that node");
  app.add_option("--shield-lookahead", tc.shield_lookahead,
                 "Lookahead shield: frozen copies and the evaluation leave the search module's "
                 "choice only where the world stepped H steps ahead has no collision (the drones "
                 "before it decide first by the same rule, the later ones and then every drone "
                 "fly the search module; 0 = off)")
      ->check(CLI::Range(0, kMaxShieldLookahead));
  app.add_flag("--shield-lookahead-auto", o.shield_lookahead_auto,
               "The lookahead shield with H = the map's longest edge in steps + 2 (a drone that "
               "starts along any edge is seen to its end and one step on)")
      ->excludes("--shield-lookahead");
  app.add_option("--plan-depth", tc.plan_depth,
                 "Decision-time rollout of the frozen copies and the evaluation: each valid action "
                 "(and the next D - 1 decisions) tried in a copy of the world, the network greedy "
                 "after it, the cheapest for the team taken (0 = off)")
      ->check(CLI::Range(0, kMaxPlanDepth));
  app.add_option_function<std::string>(
         "--plan-others", [&tc](const std::string& s) { tc.plan_others = ParsePlanOthers(s); },
         "What the other drones fly in that simulation, written into the weights: network "
         "(the default: the copies, as the frozen copies and a deployed team fly) or search")
      ->check(CLI::IsMember({"search", "network"}));
  std::string teacher = "none";
  int teacher_episodes = -1;
  app.add_option("--teacher", teacher,
                 "none | best-response: in MARL-SA round 1 the exact best response of drone 0 "
                 "against the search drones flies the first --teacher-episodes episodes, kept "
                 "as demonstrations (DQfD: their own memory, TD + large-margin loss)");
  app.add_option("--teacher-episodes", teacher_episodes,
                 "Round-1 episodes the teacher flies (default with --teacher: a third of round 1)");
  app.add_flag("--drone-blocks", tc.drone_blocks,
               "τ gets a position and a goal block for each other drone (in id order after the "
               "learner's own), so it knows which drone is where and heading where");
  app.add_flag(
      "--teacher-every-round", tc.teacher_every_round,
      "The teacher in every MARL-SA round: round k's first --teacher-episodes episodes are "
      "flown by the best response against round k - 1's frozen copy");
  app.add_flag("--dagger", tc.dagger,
               "DAgger in the teacher's episodes: the learner flies a share 1 - --dagger-beta of "
               "them and the teacher labels each of its decisions from the state it reached");
  app.add_option("--dagger-beta", tc.dagger_beta,
                 "DAgger: the share of the teacher's episodes the teacher itself flies")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--demo-capacity", tc.dqn.demo_capacity,
                 "Demonstrations kept (the oldest are overwritten past it)")
      ->check(CLI::PositiveNumber);
  app.add_option("--teacher-states", tc.teacher_states,
                 "World states the teacher may expand per task (unsolved: the learner flies)")
      ->check(CLI::PositiveNumber);
  app.add_option("--margin", tc.dqn.margin,
                 "Large-margin loss: the teacher's action must score this much above the others");
  app.add_option("--demo-weight", tc.dqn.demo_weight, "Weight of the large-margin loss");
  app.add_option("--demo-fraction", tc.dqn.demo_fraction,
                 "Fraction of each minibatch drawn from the demonstrations")
      ->check(CLI::Range(0.0, 1.0));
  std::string distil = "none";
  double distil_weight = 0.0, distil_margin = 0.0;
  app.add_option(
      "--distil", distil,
      "none | rollout: distil the decision-time rollout into MARL-SA's learner: every "
      "--distil-every-th episode of a round the learner flies (in place of the teacher, "
      "if any) and each of its decisions is labelled with the action of the rollout over "
      "its current network (the others simulated as what they fly this round), trained "
      "toward with the large-margin loss alongside TD (docs/LEARNING.md)");
  app.add_option("--distil-every", tc.distil_every,
                 "Distillation: label every K-th episode of a round (1 = every episode)")
      ->check(CLI::PositiveNumber);
  app.add_option("--distil-depth", tc.distil_depth,
                 "Distillation: the labelling rollout's depth (decisions tried before it)")
      ->check(CLI::Range(1, kMaxPlanDepth));
  app.add_option("--distil-weight", distil_weight,
                 "Distillation: weight of the large-margin loss (sets --demo-weight: one loss for "
                 "the teacher's and the rollout's labels)")
      ->check(CLI::PositiveNumber);
  app.add_option("--distil-margin", distil_margin,
                 "Distillation: the margin of that loss (sets --margin)")
      ->check(CLI::NonNegativeNumber);
  app.add_option(
         "--distil-min-gain", tc.distil_filter.min_gain,
         "Distillation: label a decision only where the rollout of the label costs the team "
         "more than K steps less than that of the network's own action (depth 1); the "
         "rest are ordinary transitions")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--distil-anchor", tc.distil_filter.anchor,
               "Distillation, with --distil-min-gain: below the gain, label with the network's own "
               "action instead");
  app.add_flag("--distil-greedy-only", tc.distil_filter.greedy_only,
               "Distillation: do not label the decisions where the learner explored (epsilon)");
  app.add_flag("--distil-search-base", tc.distil_search_base,
               "Distillation: the labelling rollout also flies each branch with the drone on the "
               "search module and counts the cheaper (as --plan-search-base)");
  app.add_option("--n-step", tc.n_step,
                 "n-step returns: targets sum the rewards of the next K decisions (1 = one-step)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--prioritized", tc.dqn.prioritized,
               "Prioritised replay (proportional, stratified, importance-sampling weights) of the "
               "learner's own transitions; demonstrations stay uniform");
  app.add_option("--priority-alpha", tc.dqn.priority_alpha,
                 "Prioritised replay: P(i) ~ (|TD error| + eps)^alpha")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--priority-beta", tc.dqn.priority_beta,
                 "Prioritised replay: initial importance-sampling exponent (rises to 1)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--priority-beta-updates", tc.dqn.priority_beta_updates,
                 "Prioritised replay: updates over which beta rises to 1")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--priority-eps", tc.dqn.priority_eps,
                 "Prioritised replay: added to |TD error| so no transition has priority 0")
      ->check(CLI::PositiveNumber);
  app.add_flag("--difference-reward", tc.difference_reward,
               "MARL-SA: the learner's reward is the team's reward minus the team's reward of the "
               "counterfactual episode in which it flies the search module (its gain over it)");
  app.add_option("--train-every", tc.train_every,
                 "Run the updates after every K-th transition of a network (DQN's update "
                 "frequency; 1 = every transition)")
      ->check(CLI::PositiveNumber);
  app.add_option("--baseline-train-every", tc.baseline_train_every,
                 "The same for independent/shared (0 = --train-every)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--train-max-steps-scale", o.train_steps_scale,
                 "Training episodes stop at this fraction of the step limit (evaluation: the full "
                 "limit); < 1 speeds up untrained baselines that fly until the limit");
  app.add_option("--max-steps", o.max_steps, "Episode step limit (0 = DefaultMaxSteps of the map)");
  app.add_option("--search-rule", search_rule,
                 "Search module rule (the other drones and the input's hint): fleet (default), "
                 "improved or paper")
      ->check(CLI::IsMember({"fleet", "improved", "paper"}));
  app.add_flag("--no-optimal", o.no_optimal, "Skip the optimal solver (no cost_ratio)");
  app.add_option("--solver-time-ms", o.solver_ms, "Optimal solver time limit per task");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    *exit_code = app.exit(e);
    return std::nullopt;
  }

  if (taught) {
    const auto unset = [&](const char* flag) { return app.count(flag) == 0; };
    if (unset("--teacher")) teacher = "best-response";
    if (unset("--teacher-episodes")) teacher_episodes = tc.episodes_per_round;
    tc.teacher_every_round = true;
    if (unset("--demo-capacity")) tc.dqn.demo_capacity = 200000;
    if (unset("--demo-weight")) tc.dqn.demo_weight = 10.0;
    if (unset("--mask")) mask = "neighbors";
    if (unset("--hidden")) hidden = {128, 128};
    if (unset("--shield-lookahead")) o.shield_lookahead_auto = true;
  }
  tc.mask = ParseActionMask(mask);
  if (per_decision) tc.discount_per_step = false;
  if (no_hint) tc.search_hint = false;
  tc.dqn.skip_in_q = skip_in_q;
  // --paper keeps the rule its published runs used (the improved rule) unless one is named; so
  // does --rules drp (the rule of skylane-drp score --policy search).
  o.rules = ParseRuleSet(rules);
  if ((o.paper || o.rules == RuleSetKind::kDrp) && app.count("--search-rule") == 0) {
    search_rule = "improved";
  }
  tc.search.rule = ParseSearchRule(search_rule);
  tc.dqn.adam.learning_rate = lr;
  if (!hidden.empty()) tc.dqn.hidden = hidden;
  if (no_target) tc.dqn.target_network = false;
  if (o.paper) ApplyPaperPreset(&tc);
  if (teacher == "best-response") {
    tc.teacher_episodes = teacher_episodes >= 0 ? teacher_episodes : tc.episodes_per_round / 3;
  } else if (teacher != "none") {
    throw std::invalid_argument("--teacher: expected none or best-response, got '" + teacher + "'");
  } else if (teacher_episodes > 0 || tc.teacher_every_round || tc.dagger) {
    throw std::invalid_argument(std::string(teacher_episodes > 0 ? "--teacher-episodes"
                                            : tc.dagger          ? "--dagger"
                                                                 : "--teacher-every-round") +
                                " needs --teacher best-response");
  }

  tc.distil = ParseDistilSource(distil);
  if (tc.distil == DistilSource::kNone) {
    for (const char* flag :
         {"--distil-every", "--distil-depth", "--distil-weight", "--distil-margin",
          "--distil-min-gain", "--distil-anchor", "--distil-greedy-only", "--distil-search-base"}) {
      if (app.count(flag) > 0) {
        throw std::invalid_argument(std::string(flag) + " needs --distil rollout");
      }
    }
  }
  // One large-margin loss for every label: --distil-weight / --distil-margin set it, and a
  // different value given for the teacher's is refused rather than silently overridden.
  const auto set_shared = [&](const char* flag, double value, const char* demo_flag,
                              double* field) {
    if (app.count(flag) == 0) return;
    if (app.count(demo_flag) > 0 && *field != value) {
      throw std::invalid_argument(std::string(flag) + " " + std::to_string(value) + " and " +
                                  demo_flag + " " + std::to_string(*field) +
                                  " set the same large-margin loss: give one of them");
    }
    *field = value;
  };
  set_shared("--distil-weight", distil_weight, "--demo-weight", &tc.dqn.demo_weight);
  set_shared("--distil-margin", distil_margin, "--margin", &tc.dqn.margin);
  if (app.count("--distil-anchor") > 0 && app.count("--distil-min-gain") == 0) {
    throw std::invalid_argument("--distil-anchor needs --distil-min-gain");
  }
  if (app.count("--distil-min-gain") > 0 && tc.distil_depth != 1) {
    throw std::invalid_argument(
        "--distil-min-gain compares depth-1 rollouts: not with "
        "--distil-depth " +
        std::to_string(tc.distil_depth));
  }

  if (methods_arg == "all") {
    o.methods = {"search", "marl-sa", "independent", "shared"};
  } else {
    std::stringstream ss(methods_arg);
    for (std::string m; std::getline(ss, m, ',');) o.methods.push_back(m);
  }
  if (o.servers.empty()) o.servers.push_back(o.server);
  o.server = o.servers.front();
  if (o.rooms == 0 && o.servers.size() > 1) o.rooms = static_cast<int>(o.servers.size());
  if (o.rooms > 0 && o.local) throw std::invalid_argument("--rooms is networked: not with --local");
  if (o.rooms > 1 && tc.dagger) {
    throw std::invalid_argument(
        "--dagger flies one episode at a time (its teacher keeps a world across the episode): "
        "not with --rooms > 1");
  }
  if (o.rooms > 1 && tc.distil != DistilSource::kNone) {
    throw std::invalid_argument(
        "--distil flies one episode at a time (its labeller is built per episode from the "
        "learner's network): not with --rooms > 1");
  }
  o.lifelong = mode == "lifelong";
  if (o.lifelong) {
    if (!o.local) throw std::invalid_argument("--mode lifelong runs --local only");
    const bool marl = o.methods == std::vector<std::string>{"marl-sa"};
    if (!marl && o.methods != std::vector<std::string>{"search"}) {
      throw std::invalid_argument(
          "--mode lifelong flies --method search (the baseline) or trains --method marl-sa, "
          "one at a time");
    }
    for (const char* flag : {"--train-horizon", "--step-cost", "--team-share", "--hops",
                             "--fleet-cost", "--deviation-margin", "--eval-last-round"}) {
      if (!marl && app.count(flag) > 0) {
        throw std::invalid_argument(std::string(flag) + " needs --method marl-sa");
      }
    }
    for (const char* flag : {"--paper", "--taught", "--teacher", "--resume", "--record-every",
                             "--plan-depth", "--drone-blocks", "--dagger", "--n-step"}) {
      if (marl && app.count(flag) > 0) {
        throw std::invalid_argument(std::string(flag) +
                                    " is one-shot only: not with --mode lifelong");
      }
    }
    if (marl) {  // lifelong defaults (docs/LIFELONG.md, "Learned drones")
      const auto unset = [&](const char* flag) { return app.count(flag) == 0; };
      if (unset("--episodes-per-round")) tc.episodes_per_round = 4;
      if (unset("--input-skip")) tc.dqn.input_skip = 0.25;
      if (unset("--hidden")) tc.dqn.hidden = {64, 64};
      if (unset("--eps-start")) tc.eps_start_first = 0.2;
      if (unset("--eps-later")) tc.eps_start_later = 0.05;
    }
    if (app.count("--eval-episodes") == 0) o.eval_episodes = marl ? 2 : 10;
  } else {
    for (const char* flag :
         {"--horizon", "--order-rate", "--train-horizon", "--step-cost", "--team-share", "--hops",
          "--fleet-cost", "--deviation-margin", "--eval-last-round"}) {
      if (app.count(flag) > 0)
        throw std::invalid_argument(std::string(flag) + " needs --mode lifelong");
    }
  }
  for (const auto& m : o.methods) {
    ParseTrainMethod(m);  // validate early
    if (!o.local && m != "marl-sa") {
      throw std::invalid_argument("networked mode trains --method marl-sa only (got " + m + ")");
    }
  }
  return o;
}

}  // namespace skylane::learner
