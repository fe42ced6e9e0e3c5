// Tests of the rollout distilled into MARL-SA's learner (TrainerConfig::distil): each label is the
// decision-time rollout's action over the learner's network with the others modelled as what they
// fly (search drones in round 1, round 1's frozen copy in round 2), the labelled episodes and the
// teacher share a round as the flags say, a stopped run resumes to the same network, bad settings
// are refused, and a distilled learner is cheaper among search drones than the same one without.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <stdexcept>
#include <string>

#include "common/learn/dqn_policy.h"
#include "common/maps/map_file.h"
#include "common/train/distil_source.h"
#include "common/train/evaluation.h"
#include "common/train/local_environment.h"
#include "common/train/trainer.h"

namespace skylane {
namespace {

std::shared_ptr<const ShortestPaths> NearGrid9() {
  const Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  return std::make_shared<ShortestPaths>(map.graph);
}

TrainerConfig DistilConfig(int rounds, int episodes) {
  TrainerConfig c;
  c.method = TrainMethod::kMarlSa;
  c.drones = 3;
  c.seed = 3;
  c.rounds = rounds;
  c.episodes_per_round = episodes;
  c.dqn = DqnConfig::Default(9);
  c.dqn.hidden = {64};
  c.dqn.input_skip = 1.0;
  c.dqn.skip_in_q = false;
  c.dqn.output_init_scale = 0.1;
  c.mask = ActionMask::kNeighbors;
  c.distil = DistilSource::kRollout;
  return c;
}

// Replays round `round` of a trainer whose network never changed (no update) and whose learner
// flew greedy (ε = 0): drone 0 on the network, the others on search (round 1) or on the network's
// frozen copy (round 2), and at each decision of drone 0 the action of a rollout of depth 1 over
// the same network, its others modelled by a second instance of what they fly. Returns the labels
// in the order the trainer stored them.
std::vector<int> ReplayLabels(const std::shared_ptr<const ShortestPaths>& paths, const Trainer& t,
                              int round) {
  const TrainerConfig& c = t.config();
  const std::string bytes = t.WeightBytes(0);
  DqnPolicy learner(bytes, paths, "learner");
  DqnPolicy labeller(bytes, paths, "labeller");
  PlanConfig plan;
  plan.depth = 1;
  plan.others = PlanOthers::kSearch;
  labeller.set_plan(plan);
  DqnPolicy frozen(bytes, paths, "frozen copy");
  DqnPolicy frozen_model(bytes, paths, "frozen copy's model");
  if (round > 1) labeller.set_plan_others_model(&frozen_model);
  SearchPolicy search(paths, c.search);
  Policy* others = round > 1 ? static_cast<Policy*>(&frozen) : &search;
  World w(paths->graph_ptr(), c.world);
  std::vector<int> labels;
  for (int k = (round - 1) * c.episodes_per_round; k < round * c.episodes_per_round; ++k) {
    w.Reset(GenerateTask(9, c.drones, c.seed, k));
    std::vector<NodeId> joint(c.drones);
    while (!w.done()) {
      for (int i = 0; i < c.drones; ++i) {
        const Observation obs = Observe(w, i);
        joint[i] = (i == 0 ? static_cast<Policy*>(&learner) : others)->Act(obs);
        if (i == 0 && obs.me().Active() && !obs.me().pos.OnEdge()) {
          labels.push_back(labeller.Act(obs));
        }
      }
      w.Step(joint);
    }
  }
  return labels;
}

// Every decision of a labelled episode carries the rollout's action: the margin action of each
// stored label, in order, is what a RolloutPolicy over the network picks from that state, with the
// search drones modelled in round 1 and round 1's frozen copy in round 2 (where the copy's
// choices differ from the search module's, so a labeller modelling search drones would not match).
TEST(DistilTest, EachLabelIsTheRolloutsActionAgainstWhatTheOthersFly) {
  auto paths = NearGrid9();
  for (const int rounds : {1, 2}) {
    TrainerConfig cfg = DistilConfig(rounds, 25);
    cfg.dqn.learn_starts = 1000000;  // no update: the labeller's network is the initial one
    cfg.dqn.input_skip = 0.05;       // the untrained network leaves the search module often
    cfg.eps_start_first = cfg.eps_start_later = cfg.eps_end = 0.0;
    LocalEnvironment env(paths, cfg.world, cfg.search);
    Trainer t(paths, cfg, &env);
    t.Run(nullptr, nullptr, 0);
    const DistilStats& ds = t.distil_stats();
    EXPECT_EQ(ds.episodes, 25 * rounds);
    const ReplayMemory& demos = t.learner(0).demos();  // round `rounds`'s labels only
    const std::vector<int> labels = ReplayLabels(paths, t, rounds);
    ASSERT_EQ(static_cast<int>(labels.size()), demos.size()) << "round " << rounds;
    int disagreements = 0;
    for (int j = 0; j < demos.size(); ++j) {
      const Transition& d = demos.at(j);
      EXPECT_EQ(d.margin_action(), labels[j]) << "round " << rounds << " label " << j;
      EXPECT_NE(std::find(d.valid.begin(), d.valid.end(), d.margin_action()), d.valid.end());
      disagreements += d.expert >= 0;
    }
    EXPECT_GT(disagreements, 5) << "round " << rounds;  // the rollout does correct the network
    EXPECT_EQ(t.learner(0).memory().size(), 0);         // every transition was labelled
  }
}

// distil_every K labels the episodes k mod K = 0 of each round, in place of the teacher there:
// the teacher flies the others, and both kinds sit in the demonstration memory.
TEST(DistilTest, EveryKthEpisodeIsLabelledInPlaceOfTheTeacher) {
  auto paths = NearGrid9();
  TrainerConfig cfg = DistilConfig(2, 30);
  cfg.distil_every = 3;
  cfg.teacher_episodes = 30;
  cfg.teacher_every_round = true;
  cfg.dqn.learn_starts = 1000000;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer t(paths, cfg, &env);
  t.Run(nullptr, nullptr, 0);
  EXPECT_EQ(t.distil_stats().episodes, 20);  // 10 a round
  EXPECT_EQ(t.teacher_stats().episodes + t.teacher_stats().unsolved, 40);
  EXPECT_GT(t.distil_stats().labels, 20);
  // Round 2's demonstrations: its teacher's and its labels.
  EXPECT_GT(t.learner(0).demos().size(), t.distil_stats().labels / 2);
}

// A run stopped after its first round and resumed from the checkpoint ends with the same network
// and the same counts as the run that was never stopped.
TEST(DistilTest, ResumedRunEqualsTheUnstoppedOne) {
  auto paths = NearGrid9();
  TrainerConfig cfg = DistilConfig(2, 60);
  cfg.distil_every = 2;
  cfg.dqn.learn_starts = 100;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer whole(paths, cfg, &env);
  whole.Run(nullptr, nullptr, 0);

  LocalEnvironment env1(paths, cfg.world, cfg.search);
  Trainer first(paths, cfg, &env1);
  std::string ckpt;
  int64_t seen = 0;
  first.Run([&](const EpisodeRecord&) { ++seen; }, [&](const std::string& b) { ckpt = b; }, 0,
            [&] { return seen == 70; });
  ASSERT_EQ(first.episode(), 70);
  LocalEnvironment env2(paths, cfg.world, cfg.search);
  Trainer resumed(paths, cfg, &env2);
  resumed.RestoreState(ckpt, "test checkpoint");
  EXPECT_EQ(resumed.distil_stats().episodes, first.distil_stats().episodes);
  resumed.Run(nullptr, nullptr, 0);
  EXPECT_EQ(resumed.WeightBytes(0), whole.WeightBytes(0));
  EXPECT_EQ(resumed.distil_stats().labels, whole.distil_stats().labels);
  EXPECT_EQ(resumed.distil_stats().disagreements, whole.distil_stats().disagreements);
  EXPECT_EQ(whole.distil_stats().episodes, 60);
  // A checkpoint without distillation does not fit a trainer with it.
  TrainerConfig plain = cfg;
  plain.distil = DistilSource::kNone;
  LocalEnvironment env3(paths, plain.world, plain.search);
  Trainer other(paths, plain, &env3);
  EXPECT_THROW(other.RestoreState(ckpt, "test checkpoint"), std::runtime_error);
}

// One decision of drone 0 in a replayed round: the rollout's label, the network's own action and
// what the label gains over it (DistilLabeller::Gain, depth-1 rollouts).
struct ReplayedDecision {
  NodeId label = kNoNode;
  NodeId base = kNoNode;
  double gain = 0.0;
  NodeId greedy = kNoNode;  // the network's raw greedy action (no shield) at the decision
};

// A DistilLabeller over the trainer's current network, built from its weight bytes (so that it is
// not the trainer's own object), the others modelled as `others` (null: search drones).
std::unique_ptr<DistilLabeller> IndependentLabeller(
    const std::shared_ptr<const ShortestPaths>& paths, const Trainer& t, bool search_base,
    Policy* others) {
  const TrainerConfig& c = t.config();
  DqnPolicy copy(t.WeightBytes(0), paths, "labeller copy");
  auto search = std::make_shared<SearchPolicy>(paths, c.search);
  auto encoder = std::make_shared<Encoder>(search, c.mask, true, 0);
  return std::make_unique<DistilLabeller>(copy.net(), encoder, c.dqn.input_skip,
                                          encoder->layout().hint(), c.shield, c.shield_lookahead, 1,
                                          search_base, others, *search);
}

// Round 1 of a trainer whose network never changed and whose learner flew greedy: every decision
// of drone 0 with its label, the network's action and the label's gain, in order.
std::vector<ReplayedDecision> ReplayRound1(const std::shared_ptr<const ShortestPaths>& paths,
                                           const Trainer& t, bool search_base) {
  const TrainerConfig& c = t.config();
  DqnPolicy learner(t.WeightBytes(0), paths, "learner");
  std::unique_ptr<DistilLabeller> labeller = IndependentLabeller(paths, t, search_base, nullptr);
  SearchPolicy search(paths, c.search);
  World w(paths->graph_ptr(), c.world);
  std::vector<ReplayedDecision> out;
  SparseVector tau;
  std::vector<int> valid;
  for (int k = 0; k < c.episodes_per_round; ++k) {
    w.Reset(GenerateTask(9, c.drones, c.seed, k));
    std::vector<NodeId> joint(c.drones);
    while (!w.done()) {
      for (int i = 0; i < c.drones; ++i) {
        const Observation obs = Observe(w, i);
        if (i == 0 && obs.me().Active() && !obs.me().pos.OnEdge()) {
          ReplayedDecision d;
          d.label = labeller->Label(obs);
          d.base = labeller->Base(obs);
          d.gain = labeller->Gain(obs, d.label);
          t.encoder().Encode(obs, &tau, &valid);
          d.greedy = t.learner(0).Greedy(tau, valid);
          out.push_back(d);
        }
        // The trainer's learner flies its raw ε-greedy action (ε = 0: the greedy one).
        joint[i] = i == 0 ? (obs.me().Active() && !obs.me().pos.OnEdge() ? out.back().greedy
                                                                         : learner.Act(obs))
                          : search.Act(obs);
      }
      w.Step(joint);
    }
  }
  return out;
}

TrainerConfig FixedNetworkConfig(int episodes) {
  TrainerConfig cfg = DistilConfig(1, episodes);
  cfg.dqn.learn_starts = 1000000;  // no update: the labeller's network is the initial one
  cfg.dqn.input_skip = 0.05;       // the untrained network leaves the search module often
  cfg.eps_start_first = cfg.eps_start_later = cfg.eps_end = 0.0;
  return cfg;
}

// The cost DistilLabeller compares is the rollout's: from the start of a task, the branch of the
// network's own action costs what the episode flown by the network among search drones costs
// (where it ends without a collision), the label is never dearer than the network's action, and it
// is strictly cheaper wherever the two differ (the base wins ties).
TEST(DistilTest, LabellerGainIsTheRolloutsCostDifference) {
  auto paths = NearGrid9();
  TrainerConfig cfg = FixedNetworkConfig(1);
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer t(paths, cfg, &env);
  std::unique_ptr<DistilLabeller> labeller = IndependentLabeller(paths, t, false, nullptr);
  DqnPolicy network(t.WeightBytes(0), paths, "network");
  SearchPolicy search(paths, cfg.search);
  int compared = 0, differ = 0;
  for (int k = 0; k < 60; ++k) {
    World w(paths->graph_ptr(), t.config().world);
    w.Reset(GenerateTask(9, 3, 11, k));
    const Observation start = Observe(w, 0);
    const NodeId label = labeller->Label(start);
    const NodeId base = labeller->Base(start);
    const double base_cost = labeller->BranchCost(start, base);
    const double gain = labeller->Gain(start, label);
    EXPECT_GE(gain, 0.0) << "task " << k;
    if (label != base) {
      EXPECT_GT(gain, 0.0) << "task " << k;
      EXPECT_DOUBLE_EQ(gain, base_cost - labeller->BranchCost(start, label)) << "task " << k;
      ++differ;
    } else {
      EXPECT_EQ(gain, 0.0) << "task " << k;
    }
    std::vector<NodeId> joint(3);
    while (!w.done()) {
      for (int i = 0; i < 3; ++i) {
        joint[i] = (i == 0 ? static_cast<Policy*>(&network) : &search)->Act(Observe(w, i));
      }
      w.Step(joint);
    }
    // A collision or the step limit ends the episode; the rollout then adds the least steps the
    // drones still flying need (and 1,000 a collision): compared where neither happened.
    if (w.truncated() || w.total_collisions() > 0) continue;
    EXPECT_DOUBLE_EQ(base_cost, w.team_cost()) << "task " << k;
    ++compared;
  }
  EXPECT_GT(compared, 25);  // measured: 25 of the first 40 tasks
  EXPECT_GT(differ, 3);     // the rollout does correct this network
}

// --distil-min-gain K: a decision is a demonstration exactly where the label gains more than K
// steps over the network's action (with its label), every other decision is an ordinary
// transition; with --distil-anchor those carry the network's own action as their label instead.
TEST(DistilTest, MinGainLabelsOnlyWhereTheRolloutGainsMoreThanK) {
  auto paths = NearGrid9();
  constexpr double kMinGain = 1.0;
  for (const bool anchor : {false, true}) {
    TrainerConfig cfg = FixedNetworkConfig(25);
    cfg.distil_filter.min_gain = kMinGain;
    cfg.distil_filter.anchor = anchor;
    LocalEnvironment env(paths, cfg.world, cfg.search);
    Trainer t(paths, cfg, &env);
    t.Run(nullptr, nullptr, 0);
    const std::vector<ReplayedDecision> decisions = ReplayRound1(paths, t, false);
    std::vector<NodeId> expected;
    int below = 0, anchored = 0;
    for (const ReplayedDecision& d : decisions) {
      if (d.gain > kMinGain) {
        expected.push_back(d.label);
      } else {
        ++below;
        if (anchor) expected.push_back(d.base), anchored += d.label != d.base;
      }
    }
    const ReplayMemory& demos = t.learner(0).demos();
    const DistilStats& ds = t.distil_stats();
    ASSERT_EQ(demos.size(), static_cast<int>(expected.size())) << "anchor " << anchor;
    for (int j = 0; j < demos.size(); ++j) {
      EXPECT_EQ(demos.at(j).margin_action(), expected[j]) << "anchor " << anchor << " label " << j;
    }
    EXPECT_EQ(ds.labels, demos.size());
    EXPECT_EQ(ds.unlabelled, anchor ? 0 : below);
    EXPECT_EQ(t.learner(0).memory().size(), anchor ? 0 : below);
    EXPECT_EQ(ds.anchored, anchored);
    // K splits the decisions: some labels kept, some below it (and some of those disagreeing).
    EXPECT_GT(static_cast<int>(decisions.size()) - below, 5) << "anchor " << anchor;
    EXPECT_GT(below, 5) << "anchor " << anchor;
    if (anchor) EXPECT_GT(anchored, 0);
  }
}

// --distil-min-gain 0 --distil-anchor keeps every label of the plain rollout: wherever the
// rollout leaves the network's action its depth-1 rollout is strictly cheaper (the base wins
// ties), so nothing is anchored, and a run that trains is the plain run byte for byte.
TEST(DistilTest, ZeroMinGainAnchoredIsThePlainRollout) {
  auto paths = NearGrid9();
  std::string weights[2];
  for (const bool filtered : {false, true}) {
    TrainerConfig cfg = DistilConfig(2, 40);
    cfg.dqn.learn_starts = 100;
    if (filtered) cfg.distil_filter.min_gain = 0.0, cfg.distil_filter.anchor = true;
    LocalEnvironment env(paths, cfg.world, cfg.search);
    Trainer t(paths, cfg, &env);
    t.Run(nullptr, nullptr, 0);
    weights[filtered] = t.WeightBytes(0);
    if (filtered) {
      EXPECT_EQ(t.distil_stats().anchored, 0);
      EXPECT_EQ(t.distil_stats().unlabelled, 0);
      EXPECT_GT(t.distil_stats().disagreements, 5);
    }
  }
  EXPECT_EQ(weights[0], weights[1]);
}

// --distil-greedy-only: the decisions where the learner explored (its ε-greedy action is not its
// greedy one) are ordinary transitions; every demonstration's action is the network's greedy one.
TEST(DistilTest, GreedyOnlyLeavesExploredDecisionsUnlabelled) {
  auto paths = NearGrid9();
  int explored_demos[2] = {0, 0};
  for (const bool greedy_only : {false, true}) {
    TrainerConfig cfg = FixedNetworkConfig(25);
    cfg.eps_start_first = cfg.eps_end = 0.5;
    cfg.distil_filter.greedy_only = greedy_only;
    LocalEnvironment env(paths, cfg.world, cfg.search);
    Trainer t(paths, cfg, &env);
    t.Run(nullptr, nullptr, 0);
    const ReplayMemory& demos = t.learner(0).demos();
    for (int j = 0; j < demos.size(); ++j) {
      const Transition& d = demos.at(j);
      explored_demos[greedy_only] += d.action != t.learner(0).Greedy(d.state, d.valid);
    }
    const DistilStats& ds = t.distil_stats();
    EXPECT_EQ(ds.labels, demos.size());
    EXPECT_EQ(ds.unlabelled, t.learner(0).memory().size());
    if (greedy_only) {
      EXPECT_GT(ds.unlabelled, 10);
      EXPECT_GT(ds.labels, 10);
    }
  }
  EXPECT_GT(explored_demos[0], 10);  // without the flag the explored decisions are labelled
  EXPECT_EQ(explored_demos[1], 0);
}

// --distil-search-base: each label is the rollout's action with every branch also flown with the
// drone on the search module (the cheaper counting), which is not always the plain rollout's.
TEST(DistilTest, SearchBaseLabelsAreTheSearchBaseRollouts) {
  auto paths = NearGrid9();
  TrainerConfig cfg = FixedNetworkConfig(25);
  cfg.distil_search_base = true;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer t(paths, cfg, &env);
  t.Run(nullptr, nullptr, 0);
  const std::vector<ReplayedDecision> with = ReplayRound1(paths, t, true);
  const std::vector<ReplayedDecision> plain = ReplayRound1(paths, t, false);
  const ReplayMemory& demos = t.learner(0).demos();
  ASSERT_EQ(demos.size(), static_cast<int>(with.size()));
  int differ = 0;
  for (int j = 0; j < demos.size(); ++j) {
    EXPECT_EQ(demos.at(j).margin_action(), with[j].label) << "label " << j;
    differ += with[j].label != plain[j].label;
  }
  EXPECT_GT(differ, 3);
}

TEST(DistilTest, BadSettingsAreRefusedByName) {
  auto paths = NearGrid9();
  const auto message = [&](TrainerConfig c) {
    LocalEnvironment env(paths, c.world, c.search);
    try {
      Trainer t(paths, c, &env);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  TrainerConfig c = DistilConfig(1, 10);
  c.distil_every = 0;
  EXPECT_EQ(message(c), "Trainer: distil_every must be >= 1 (got 0)");
  c = DistilConfig(1, 10);
  c.distil_depth = 0;
  EXPECT_EQ(message(c), "Trainer: distil_depth must be in 1..4 (got 0)");
  c.distil_depth = 5;
  EXPECT_EQ(message(c), "Trainer: distil_depth must be in 1..4 (got 5)");
  c.distil_depth = 2;
  EXPECT_EQ(message(c), "accepted");
  c.distil_filter.min_gain = 0.0;
  EXPECT_EQ(message(c),
            "Trainer: distil_filter.min_gain compares depth-1 rollouts: needs distil_depth 1 "
            "(got 2)");
  c = DistilConfig(1, 10);
  c.distil_filter.anchor = true;
  EXPECT_EQ(message(c), "Trainer: distil_filter.anchor needs a min_gain >= 0 (got -1.000000)");
  EXPECT_EQ(ParseDistilSource("rollout"), DistilSource::kRollout);
  EXPECT_EQ(ParseDistilSource("none"), DistilSource::kNone);
  try {
    ParseDistilSource("teacher");
    ADD_FAILURE() << "accepted 'teacher'";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--distil: expected none or rollout, got 'teacher'");
  }
  // The baselines are not MARL-SA's learner: they fly as without distillation.
  c = DistilConfig(1, 10);
  c.method = TrainMethod::kShared;
  LocalEnvironment env(paths, c.world, c.search);
  Trainer shared(paths, c, &env);
  EXPECT_EQ(shared.config().distil, DistilSource::kNone);
}

// The learning test: 1,500 episodes of round 1 on near-grid9, seed 3. The learner distilled from
// the rollout (every episode labelled) is cheaper among search drones on 300 held-back tasks than
// the same learner without distillation by more than 1%, at a goal rate of at least 0.99 and with
// no more collisions.
TEST(DistilTest, DistilledLearnerIsCheaperAmongSearchDrones) {
  auto paths = NearGrid9();
  SearchPolicy search(paths);
  std::vector<Task> tasks;
  for (int k = 0; k < 300; ++k) tasks.push_back(GenerateTask(9, 3, 777, k));
  EvalMetrics m[2];  // without, with distillation
  for (const int variant : {0, 1}) {
    TrainerConfig c = DistilConfig(1, 1500);
    if (variant == 0) c.distil = DistilSource::kNone;
    LocalEnvironment env(paths, c.world, c.search);
    Trainer t(paths, c, &env);
    t.Run(nullptr, nullptr, 0);
    auto policies = t.EvaluationPolicies(1);
    std::vector<Policy*> team = {policies[0].get(), &search, &search};
    m[variant] = Evaluate(*paths, t.config().world, tasks, team);
    std::cout << "distil " << variant << ": goal " << m[variant].goal_rate << " cost "
              << m[variant].mean_team_cost << " collisions " << m[variant].collision_rate << "\n";
  }
  // Measured: without 0.982 / 30.14 / 1% collisions, with 0.999 / 29.54 / none.
  EXPECT_GE(m[1].goal_rate, 0.99);
  EXPECT_LE(m[1].collision_rate, m[0].collision_rate);
  EXPECT_LT(m[1].mean_team_cost, 0.99 * m[0].mean_team_cost);
}

}  // namespace
}  // namespace skylane
