// Tests of MARL-SA training: with a small budget on near-grid9 the learner clearly beats an
// ε-random drone; checkpoints restore the exact training state; the round switch hands the
// learner's frozen copy to the other drones.
#include <gtest/gtest.h>

#include <iostream>

#include "common/learn/byte_io.h"
#include "common/learn/dqn_policy.h"
#include "common/maps/map_file.h"
#include "common/solver/best_response.h"
#include "common/train/evaluation.h"
#include "common/train/local_environment.h"
#include "common/train/trainer.h"

namespace skylane {
namespace {

std::shared_ptr<const ShortestPaths> NearGrid9() {
  const Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  return std::make_shared<ShortestPaths>(map.graph);
}

// A drone that picks uniformly among waiting and its neighbours (ε-greedy with ε = 1).
class RandomPolicy : public Policy {
 public:
  RandomPolicy(const Graph& g, uint64_t seed) : graph_(g), rng_(seed) {}
  NodeId Act(const Observation& obs) override {
    const DroneState& me = obs.me();
    if (me.pos.OnEdge()) return me.pos.next;
    const auto& nb = graph_.Neighbors(me.pos.node);
    const uint64_t k = rng_.Uniform(nb.size() + 1);
    return k == nb.size() ? me.pos.node : nb[k].node;
  }
  std::string name() const override { return "random"; }

 private:
  const Graph& graph_;
  Rng rng_;
};

// Drone 0 flies `first`, the others the search module; returns the metrics on fixed tasks.
EvalMetrics EvalWithSearchOthers(const std::shared_ptr<const ShortestPaths>& paths, Policy* first,
                                 const WorldConfig& world) {
  SearchPolicy search(paths);
  std::vector<Task> tasks;
  for (int k = 0; k < 300; ++k) tasks.push_back(GenerateTask(9, 3, 777, k));
  std::vector<Policy*> policies = {first, &search, &search};
  return Evaluate(*paths, world, tasks, policies);
}

TrainerConfig SmallConfig() {
  TrainerConfig c;
  c.method = TrainMethod::kMarlSa;
  c.drones = 3;
  c.rounds = 1;
  c.episodes_per_round = 3000;
  c.seed = 3;
  c.dqn = DqnConfig::Default(9);
  c.dqn.gamma = 0.99;
  c.discount_per_step = true;
  c.collision_penalty = 100;
  // Learn from zero: the search hint is an input but there is no skip (no prior toward it), so
  // the result depends on the learning.
  c.search_hint = true;
  c.dqn.input_skip = 0.0;
  return c;
}

TEST(MarlSaTest, LearnerBeatsEpsilonRandomOnNearGrid9) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer trainer(paths, cfg, &env);
  trainer.Run(nullptr, nullptr, 0);
  EXPECT_EQ(trainer.episode(), 3000);
  EXPECT_GT(trainer.learner(0).updates(), 1000);

  auto policies = trainer.EvaluationPolicies(1);
  const WorldConfig world = trainer.config().world;
  const EvalMetrics learned = EvalWithSearchOthers(paths, policies[0].get(), world);
  RandomPolicy random(paths->graph(), 5);
  const EvalMetrics rnd = EvalWithSearchOthers(paths, &random, world);
  // ε-random reaches ~0.75 of the goals (the search drones mostly dodge it) at a high cost; the
  // learner must clearly beat it on goal rate, on episodes where everyone arrives, and on cost.
  EXPECT_GT(learned.goal_rate, rnd.goal_rate + 0.05)
      << "learned " << learned.goal_rate << " random " << rnd.goal_rate;
  EXPECT_GT(learned.all_arrived_episodes, rnd.all_arrived_episodes + 20);
  EXPECT_GT(learned.goal_rate, 0.85);
  EXPECT_LT(learned.mean_team_cost, 0.8 * rnd.mean_team_cost);
  std::cout << "learned goal " << learned.goal_rate << " all-arrived "
            << learned.all_arrived_episodes << " cost " << learned.mean_team_cost
            << "; random goal " << rnd.goal_rate << " all-arrived " << rnd.all_arrived_episodes
            << " cost " << rnd.mean_team_cost << "\n";
}

TEST(MarlSaTest, CheckpointRestoresTheExactState) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 2;
  cfg.episodes_per_round = 60;
  cfg.dqn.learn_starts = 50;
  std::vector<EpisodeRecord> a_rows, b_rows;
  std::string saved;
  {
    LocalEnvironment env(paths, cfg.world, cfg.search);
    Trainer a(paths, cfg, &env);
    a.Run([&](const EpisodeRecord& r) { a_rows.push_back(r); },
          [&](const std::string& bytes) {
            if (saved.empty()) saved = bytes;  // the first checkpoint: episode 40
          },
          40);
  }
  ASSERT_FALSE(saved.empty());
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer b(paths, cfg, &env);
  b.RestoreState(saved);
  EXPECT_EQ(b.episode(), 40);
  b.Run([&](const EpisodeRecord& r) { b_rows.push_back(r); }, nullptr, 0);
  ASSERT_EQ(b_rows.size(), 80u);
  for (size_t i = 0; i < b_rows.size(); ++i) {
    const EpisodeRecord& x = a_rows[40 + i];
    const EpisodeRecord& y = b_rows[i];
    EXPECT_EQ(x.episode, y.episode);
    EXPECT_EQ(x.round, y.round);
    EXPECT_EQ(x.team_cost, y.team_cost) << "episode " << x.episode;
    EXPECT_EQ(x.arrived, y.arrived);
    EXPECT_DOUBLE_EQ(x.loss, y.loss);
  }
  // A checkpoint of another configuration is refused.
  TrainerConfig other = cfg;
  other.seed = 99;
  Trainer c(paths, other, &env);
  EXPECT_THROW(c.RestoreState(saved), std::runtime_error);
}

// A checkpoint taken in round 2 carries what the run did before it: after the restore the
// trainer reports round 1's weights and the teacher's counts of round 1, and ends with the same
// round weights and counts as the uninterrupted run.
TEST(MarlSaTest, ACheckpointKeepsTheFinishedRoundsAndTheTeacherCounts) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 3;
  cfg.episodes_per_round = 30;
  cfg.dqn.learn_starts = 20;
  cfg.teacher_episodes = 10;
  std::string saved;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer a(paths, cfg, &env);
  a.Run(
      nullptr,
      [&](const std::string& bytes) {
        if (saved.empty() && a.episode() == 45) saved = bytes;
      },
      15);
  ASSERT_FALSE(saved.empty());
  ASSERT_EQ(a.round_weights().size(), 3u);
  ASSERT_EQ(a.teacher_stats().episodes + a.teacher_stats().unsolved, 10);
  Trainer b(paths, cfg, &env);
  b.RestoreState(saved);
  EXPECT_EQ(b.episode(), 45);
  EXPECT_FALSE(b.restored_without_history());
  ASSERT_EQ(b.round_weights().size(), 1u);
  EXPECT_EQ(b.round_weights()[0], a.round_weights()[0]);
  EXPECT_EQ(b.teacher_stats().episodes, a.teacher_stats().episodes);
  EXPECT_EQ(b.teacher_stats().demonstrations, a.teacher_stats().demonstrations);
  EXPECT_EQ(b.teacher_stats().states_expanded, a.teacher_stats().states_expanded);
  ASSERT_TRUE(b.Run(nullptr, nullptr, 0));
  EXPECT_EQ(b.round_weights(), a.round_weights());
  EXPECT_EQ(b.teacher_stats().deviations, a.teacher_stats().deviations);
  EXPECT_EQ(b.teacher_stats().unsolved, a.teacher_stats().unsolved);

  // The same checkpoint in version 3 (without the history: the round count, round 1's weights and
  // 11 teacher counts cut, a checksum of its own) is still read; round 1's weights are unknown.
  const size_t history =
      sizeof(uint32_t) + sizeof(uint64_t) + a.round_weights()[0].size() + 11 * sizeof(int64_t);
  ByteWriter v3;
  v3.str() = saved.substr(0, saved.size() - sizeof(uint64_t) - history);
  v3.str()[4] = 3;
  v3.Put<uint64_t>(Fnv1a(v3.str().data(), v3.str().size()));
  Trainer old(paths, cfg, &env);
  old.RestoreState(v3.str(), "v3.ckpt");
  EXPECT_TRUE(old.restored_without_history());
  EXPECT_EQ(old.episode(), 45);
  EXPECT_EQ(old.round_weights(), std::vector<std::string>{""});
  EXPECT_EQ(old.teacher_stats().episodes, 0);
  ASSERT_TRUE(old.Run(nullptr, nullptr, 0));
  ASSERT_EQ(old.round_weights().size(), 3u);
  EXPECT_TRUE(old.round_weights()[0].empty());
  EXPECT_EQ(old.round_weights()[2], a.round_weights()[2]);
}

TEST(MarlSaTest, ACheckpointWithOneFlippedBitIsRefusedBeforeUse) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 1;
  cfg.episodes_per_round = 30;
  cfg.dqn.learn_starts = 20;
  std::string saved;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  {
    Trainer a(paths, cfg, &env);
    a.Run(
        nullptr, [&](const std::string& bytes) { saved = bytes; }, 0);
  }
  ASSERT_GT(saved.size(), 100u);
  // Every 97th byte and the very last, one bit each: the header says what it is not, everything
  // else fails the checksum, which is checked before any field is used.
  std::vector<size_t> positions;
  for (size_t i = 8; i < saved.size(); i += 97) positions.push_back(i);
  positions.push_back(saved.size() - 1);
  for (const size_t i : positions) {
    for (const int bit : {0, 5}) {
      std::string bad = saved;
      bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
      Trainer b(paths, cfg, &env);
      try {
        b.RestoreState(bad, "run/marl-sa.ckpt");
        ADD_FAILURE() << "byte " << i << " bit " << bit << " accepted";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("run/marl-sa.ckpt: checksum mismatch"),
                  std::string::npos)
            << e.what();
      }
      EXPECT_EQ(b.episode(), 0) << "nothing restored from a corrupted checkpoint";
    }
  }
  std::string version = saved;
  version[4] = 2;
  Trainer v(paths, cfg, &env);
  try {
    v.RestoreState(version, "old.ckpt");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("old.ckpt: unsupported checkpoint version 2"),
              std::string::npos)
        << e.what();
  }
  Trainer ok(paths, cfg, &env);
  ok.RestoreState(saved);
  EXPECT_EQ(ok.episode(), 30);
}

TEST(MarlSaTest, RunStopsWhenAskedAndCheckpointsFirst) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 1;
  cfg.episodes_per_round = 40;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer a(paths, cfg, &env);
  int seen = 0;
  std::string saved;
  const bool finished =
      a.Run([&](const EpisodeRecord&) { ++seen; }, [&](const std::string& bytes) { saved = bytes; },
            0, [&] { return seen == 13; });
  EXPECT_FALSE(finished);
  EXPECT_EQ(a.episode(), 13);
  Trainer b(paths, cfg, &env);
  b.RestoreState(saved);
  EXPECT_EQ(b.episode(), 13);
  EXPECT_TRUE(b.Run(nullptr, nullptr, 0));
  EXPECT_EQ(b.episode(), 40);
}

TEST(MarlSaTest, TrainEveryRunsOneUpdatePerKTransitions) {
  // Baselines with three learning drones: K = 3 for them gives a third of the updates of K = 1
  // on the same transitions (ε-greedy acting uses its own stream, so the episodes match only
  // until the networks differ; count transitions from the replay memory instead).
  auto paths = NearGrid9();
  for (const TrainMethod method : {TrainMethod::kShared, TrainMethod::kIndependent}) {
    TrainerConfig cfg = SmallConfig();
    cfg.method = method;
    cfg.rounds = 1;
    cfg.episodes_per_round = 40;
    cfg.dqn.learn_starts = 0;
    cfg.dqn.replay_capacity = 100000;  // never wraps: its size counts the transitions
    cfg.baseline_train_every = 3;
    LocalEnvironment env(paths, cfg.world, cfg.search);
    Trainer t(paths, cfg, &env);
    t.Run(nullptr, nullptr, 0);
    for (int i = 0; i < t.num_learners(); ++i) {
      const int64_t transitions = t.learner(i).memory().size();
      ASSERT_GT(transitions, 30);
      EXPECT_EQ(t.learner(i).updates(), transitions / 3)
          << ToString(method) << " network " << i << ": " << transitions << " transitions";
    }
  }
  // train_every stays the MARL-SA learner's: 1 = an update per transition.
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 1;
  cfg.episodes_per_round = 40;
  cfg.dqn.learn_starts = 0;
  cfg.dqn.replay_capacity = 100000;
  cfg.baseline_train_every = 3;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer t(paths, cfg, &env);
  t.Run(nullptr, nullptr, 0);
  EXPECT_EQ(t.learner(0).updates(), t.learner(0).memory().size());
  TrainerConfig bad = cfg;
  bad.train_every = 0;
  EXPECT_THROW(Trainer(paths, bad, &env), std::invalid_argument);
}

// The best-response teacher (DQfD) in round 1: with it the learner among search drones flies
// cheaper runs than the same learner trained without it (same budget, same seed), and what the
// teacher did is counted.
TEST(MarlSaTest, TheBestResponseTeacherMakesTheLearnerCheaperAmongSearchDrones) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 1;
  cfg.episodes_per_round = 1500;
  cfg.dqn.input_skip = 1.0;
  cfg.dqn.skip_in_q = false;
  cfg.dqn.output_init_scale = 0.1;
  cfg.dqn.hidden = {64};
  cfg.mask = ActionMask::kNeighbors;
  double cost[2] = {0, 0};
  for (const int teacher : {0, 1}) {
    TrainerConfig c = cfg;
    c.teacher_episodes = teacher ? 1500 : 0;
    LocalEnvironment env(paths, c.world, c.search);
    Trainer t(paths, c, &env);
    t.Run(nullptr, nullptr, 0);
    const TeacherStats& ts = t.teacher_stats();
    if (teacher) {
      EXPECT_EQ(ts.episodes + ts.unsolved, 1500);
      EXPECT_GT(ts.episodes, 1400);
      EXPECT_EQ(t.learner(0).demos().size(), ts.demonstrations);
      EXPECT_EQ(t.learner(0).memory().size(), 0);  // every episode was the teacher's
      EXPECT_GT(ts.deviations, 100);               // it often leaves the search module's choice
      EXPECT_EQ(ts.outside_mask, 0);               // the neighbours mask allows all of them
    } else {
      EXPECT_EQ(ts.demonstrations, 0);
      EXPECT_EQ(t.learner(0).demos().size(), 0);
    }
    auto policies = t.EvaluationPolicies(1);
    const EvalMetrics m = EvalWithSearchOthers(paths, policies[0].get(), t.config().world);
    cost[teacher] = m.mean_team_cost;
    std::cout << "teacher " << teacher << ": goal " << m.goal_rate << " cost " << m.mean_team_cost
              << "\n";
    EXPECT_GT(m.goal_rate, 0.9);
  }
  EXPECT_LT(cost[1], 0.97 * cost[0]);
}

// n-step returns: with no update made (the network never changes, so both runs fly the same
// episodes), the 3-step memory holds exactly the one-step transitions folded three at a time:
// the discounted reward sum, the product of the discounts, the state three decisions later, and
// fewer steps at an episode's end.
TEST(MarlSaTest, NStepTransitionsFoldTheOneStepOnes) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 1;
  cfg.episodes_per_round = 30;
  cfg.dqn.learn_starts = 1000000;  // no update: both runs act identically
  cfg.dqn.replay_capacity = 100000;
  std::vector<Transition> one, three;
  for (const int n : {1, 3}) {
    TrainerConfig c = cfg;
    c.n_step = n;
    LocalEnvironment env(paths, c.world, c.search);
    Trainer t(paths, c, &env);
    t.Run(nullptr, nullptr, 0);
    EXPECT_EQ(t.learner(0).updates(), 0);
    std::vector<Transition>& out = n == 1 ? one : three;
    for (int i = 0; i < t.learner(0).memory().size(); ++i)
      out.push_back(t.learner(0).memory().at(i));
  }
  ASSERT_GT(one.size(), 60u);
  ASSERT_EQ(one.size(), three.size());
  // An episode ends after a terminal transition or where the next state is not the next one's.
  auto ends_after = [&](size_t j) {
    return one[j].discount == 0.0f || j + 1 == one.size() || !(one[j].next == one[j + 1].state);
  };
  int folded_three = 0, shorter = 0;
  for (size_t j = 0; j < one.size(); ++j) {
    double reward = 0.0, discount = 1.0;
    size_t last = j;
    for (size_t m = j; m < j + 3; ++m) {
      reward += discount * one[m].reward;
      discount *= one[m].discount;
      last = m;
      if (ends_after(m)) break;
    }
    (last == j + 2 ? folded_three : shorter) += 1;
    EXPECT_TRUE(three[j].state == one[j].state) << j;
    EXPECT_EQ(three[j].action, one[j].action) << j;
    EXPECT_NEAR(three[j].reward, reward, 1e-5) << j;
    EXPECT_NEAR(three[j].discount, discount, 1e-6) << j;
    EXPECT_TRUE(three[j].next == one[last].next) << j;
    EXPECT_EQ(three[j].next_valid, one[last].next_valid) << j;
  }
  EXPECT_GT(folded_three, 10);
  EXPECT_GT(shorter, 20);  // the last two decisions of every episode
}

// Records what the trainer hands to the non-learning drones.
class SpyEnvironment : public LocalEnvironment {
 public:
  using LocalEnvironment::LocalEnvironment;
  void SetOthersPolicy(const std::string& format, const std::string& bytes, int version) override {
    calls.push_back({format, bytes, version});
    LocalEnvironment::SetOthersPolicy(format, bytes, version);
  }
  struct Call {
    std::string format, bytes;
    int version;
  };
  std::vector<Call> calls;
};

TEST(MarlSaTest, RoundsHandTheFrozenCopyToTheOthers) {
  auto paths = NearGrid9();
  TrainerConfig cfg = SmallConfig();
  cfg.rounds = 3;
  cfg.episodes_per_round = 20;
  cfg.dqn.learn_starts = 32;
  SpyEnvironment env(paths, cfg.world, cfg.search);
  Trainer t(paths, cfg, &env);
  t.Run(nullptr, nullptr, 0);
  ASSERT_EQ(env.calls.size(), 3u);
  EXPECT_TRUE(env.calls[0].bytes.empty());  // round 1: the search module
  EXPECT_EQ(env.calls[1].version, 1);
  EXPECT_EQ(env.calls[2].version, 2);
  EXPECT_EQ(env.calls[1].format, kDqnWeightsFormat);
  EXPECT_NO_THROW(DqnPolicy(env.calls[2].bytes, paths));
  EXPECT_TRUE(env.calls[1].bytes != env.calls[2].bytes);  // the learner kept training
}

}  // namespace
}  // namespace skylane

namespace skylane {
namespace {

// Σ over the steps of (team reward − penalty × collisions) of `task` with drone 0 flying
// `actions` (one per step; the idle action once they run out or on an edge) or, when empty, the
// search module, and the other drones the search module.
double EpisodeReturn(const std::shared_ptr<const ShortestPaths>& paths, const WorldConfig& wc,
                     const Task& task, const std::vector<NodeId>& actions, double penalty) {
  World w(paths->graph_ptr(), wc);
  w.Reset(task);
  SearchPolicy search(paths);
  std::vector<NodeId> joint(task.NumDrones());
  double sum = 0.0;
  while (!w.done()) {
    for (int i = 0; i < w.NumDrones(); ++i) joint[i] = search.Act(Observe(w, i));
    const DroneState& d0 = w.drones()[0];
    if (!actions.empty() && d0.Active() && !d0.pos.OnEdge()) {
      const size_t t = static_cast<size_t>(w.step());
      joint[0] = t < actions.size() ? actions[t] : d0.pos.node;
    }
    const StepResult r = w.Step(joint);
    sum += r.team_reward - penalty * r.collisions;
  }
  return sum;
}

TrainerConfig DifferenceConfig() {
  TrainerConfig c = SmallConfig();
  c.rounds = 1;
  c.episodes_per_round = 40;
  c.difference_reward = true;
  c.reward_scale = 1.0;  // rewards in steps
  c.dqn.gamma = 1.0;     // undiscounted: an episode's rewards sum to its return
  c.dqn.learn_starts = 1000000;
  return c;
}

// Difference rewards give the learner the team's gain over the search module: with the
// best-response teacher flying every episode, each episode's demonstrations sum to the team
// return of the teacher's run minus that of the all-search run of the same task (computed here
// on a world of its own), never negative and positive where the teacher found a better plan.
TEST(MarlSaTest, DifferenceRewardsSumToTheTeamsGainOverTheSearchModule) {
  auto paths = NearGrid9();
  TrainerConfig cfg = DifferenceConfig();
  cfg.teacher_episodes = cfg.episodes_per_round;
  cfg.mask = ActionMask::kNeighbors;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer t(paths, cfg, &env);
  t.Run(nullptr, nullptr, 0);
  ASSERT_EQ(t.teacher_stats().unsolved, 0);
  const ReplayMemory& demos = t.learner(0).demos();
  ASSERT_EQ(t.learner(0).memory().size(), 0);
  const WorldConfig wc = t.config().world;
  int episode = 0, positive = 0;
  double sum = 0.0;
  for (int i = 0; i < demos.size(); ++i) {
    sum += demos.at(i).reward;
    if (demos.at(i).discount != 0.0f) continue;  // the episode's last (terminal) transition
    const Task task = GenerateTask(9, 3, cfg.seed, episode);
    World w(paths->graph_ptr(), wc);
    w.Reset(task);
    SearchPolicy search(paths);
    std::vector<Policy*> others = {nullptr, &search, &search};
    const BestResponseResult br = SolveBestResponse(w, 0, others, cfg.teacher_states);
    ASSERT_TRUE(br.solved);
    const double gain = EpisodeReturn(paths, wc, task, br.actions, cfg.collision_penalty) -
                        EpisodeReturn(paths, wc, task, {}, cfg.collision_penalty);
    EXPECT_NEAR(sum, gain, 1e-4) << "episode " << episode;
    EXPECT_GE(sum, -1e-4) << "episode " << episode;
    positive += sum > 0.5;
    sum = 0.0;
    ++episode;
  }
  EXPECT_EQ(episode, cfg.episodes_per_round);
  EXPECT_GT(positive, 3);  // the teacher beats the search module on some tasks
}

// A learner that flies exactly the search module's choice (greedy, ε = 0, a skip that dominates)
// changes nothing, so every difference reward is 0; the plain team reward mostly is not.
TEST(MarlSaTest, DifferenceRewardsAreZeroForTheSearchModulesOwnActions) {
  auto paths = NearGrid9();
  for (const bool difference : {true, false}) {
    TrainerConfig cfg = DifferenceConfig();
    cfg.difference_reward = difference;
    cfg.eps_start_first = 0.0;
    cfg.eps_end = 0.0;
    cfg.dqn.input_skip = 1000.0;
    cfg.dqn.skip_in_q = false;
    LocalEnvironment env(paths, cfg.world, cfg.search);
    Trainer t(paths, cfg, &env);
    t.Run(nullptr, nullptr, 0);
    const ReplayMemory& m = t.learner(0).memory();
    ASSERT_GT(m.size(), 60);
    int nonzero = 0;
    for (int i = 0; i < m.size(); ++i) nonzero += m.at(i).reward != 0.0f;
    if (difference) {
      EXPECT_EQ(nonzero, 0);
    } else {
      EXPECT_GT(nonzero, m.size() / 2);  // 0 only where arrivals cancel the step's cost
    }
  }
}

}  // namespace
}  // namespace skylane
