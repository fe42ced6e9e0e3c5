// Tests of the best-response teacher beyond round 1: in every round it flies the exact best
// response against that round's frozen copy, and with DAgger it labels the learner's own
// decisions (the counts add up, the labels are the teacher's, and the learner gains from them).
#include <gtest/gtest.h>

#include <iostream>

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

// MARL-SA on near-grid9, `rounds` x `episodes`, with the teacher flying every episode of each
// round it teaches.
TrainerConfig TeacherConfig(int rounds, int episodes) {
  TrainerConfig c;
  c.method = TrainMethod::kMarlSa;
  c.drones = 3;
  c.seed = 3;
  c.rounds = rounds;
  c.episodes_per_round = episodes;
  c.teacher_episodes = episodes;
  c.dqn = DqnConfig::Default(9);
  c.dqn.hidden = {64};
  c.dqn.input_skip = 1.0;
  c.dqn.skip_in_q = false;
  c.dqn.output_init_scale = 0.1;
  c.mask = ActionMask::kNeighbors;
  return c;
}

// Round 2's teacher answers round 1's frozen copy: each round-2 episode it flies costs exactly
// the best response against that copy (solved here on a world of its own), where without
// --teacher-every-round the same episodes cost what the learner flies.
TEST(TeacherTest, EveryRoundTheTeacherIsTheBestResponseToThatRoundsOthers) {
  auto paths = NearGrid9();
  TrainerConfig cfg = TeacherConfig(2, 30);
  cfg.dqn.learn_starts = 1000000;  // no update: the frozen copy is the initial network
  int differs = 0;
  for (const bool every : {true, false}) {
    TrainerConfig c = cfg;
    c.teacher_every_round = every;
    LocalEnvironment env(paths, c.world, c.search);
    Trainer t(paths, c, &env);
    std::vector<EpisodeRecord> records;
    t.Run([&](const EpisodeRecord& r) { records.push_back(r); }, nullptr, 0);
    ASSERT_EQ(records.size(), 60u);
    const TeacherStats& ts = t.teacher_stats();
    EXPECT_EQ(ts.episodes + ts.unsolved, every ? 60 : 30);
    DqnPolicy frozen(t.WeightBytes(0), paths, "round 1 copy");
    World w(paths->graph_ptr(), t.config().world);
    int solved = 0;
    for (int k = 30; k < 60; ++k) {
      const Task task = GenerateTask(9, 3, c.seed, k);
      w.Reset(task);
      std::vector<Policy*> others = {nullptr, &frozen, &frozen};
      const BestResponseResult br = SolveBestResponse(w, 0, others, c.teacher_states, paths.get());
      if (!br.solved) continue;
      ++solved;
      if (every) {
        EXPECT_EQ(records[k].team_cost, br.team_cost) << "episode " << k;
        EXPECT_EQ(records[k].arrived, 3) << "episode " << k;
        EXPECT_FALSE(records[k].collision) << "episode " << k;
      } else {
        differs += records[k].team_cost != br.team_cost;
      }
    }
    EXPECT_GT(solved, 20);
  }
  EXPECT_GT(differs, 0);  // the untaught round 2 is not the best response already
}

// DAgger with the learner flying every teacher episode (beta 0): every stored demonstration is a
// label, the labels that disagree carry the teacher's action, each disagreement is followed by a
// new solve, and a label is always an action the teacher's own run could take.
TEST(TeacherTest, DaggerLabelsTheLearnersDecisions) {
  auto paths = NearGrid9();
  TrainerConfig cfg = TeacherConfig(1, 60);
  cfg.dagger = true;
  cfg.dagger_beta = 0.0;
  cfg.eps_start_first = 0.5;  // the learner strays from the plan often
  cfg.dqn.learn_starts = 1000000;
  LocalEnvironment env(paths, cfg.world, cfg.search);
  Trainer t(paths, cfg, &env);
  t.Run(nullptr, nullptr, 0);
  const TeacherStats& ts = t.teacher_stats();
  EXPECT_EQ(ts.episodes, 0);  // beta 0: the teacher flies none itself
  EXPECT_EQ(ts.dagger_episodes + ts.unsolved, 60);
  EXPECT_GT(ts.disagreements, 20);
  EXPECT_EQ(t.learner(0).demos().size(), ts.labels);
  EXPECT_EQ(ts.demonstrations, ts.labels);
  int with_expert = 0;
  for (int i = 0; i < t.learner(0).demos().size(); ++i) {
    const Transition& d = t.learner(0).demos().at(i);
    if (d.expert < 0) continue;
    ++with_expert;
    EXPECT_NE(d.expert, d.action);
    EXPECT_NE(std::find(d.valid.begin(), d.valid.end(), d.expert), d.valid.end());
  }
  EXPECT_EQ(with_expert, ts.disagreements);
  // A disagreement leads to a new solve at the learner's next decision (unless the episode ends).
  EXPECT_GT(ts.resolves, ts.disagreements / 2);
  EXPECT_LE(ts.resolves - ts.resolves_unsolved, ts.disagreements);
  // Beta 0.5: about half the teacher's episodes are the teacher's own, the same ones every run.
  TrainerConfig half = cfg;
  half.dagger_beta = 0.5;
  LocalEnvironment env2(paths, half.world, half.search);
  Trainer t2(paths, half, &env2);
  t2.Run(nullptr, nullptr, 0);
  EXPECT_GT(t2.teacher_stats().episodes, 15);
  EXPECT_GT(t2.teacher_stats().dagger_episodes, 15);
}

// The learning test: 1,500 episodes of round 1 on near-grid9, every one taught. With DAgger the
// learner among search drones is cheaper than the same learner untaught (same seed and budget),
// and reaches its goals more often than the learner taught by the teacher's own runs alone, which
// never sees the states its own mistakes lead to.
TEST(TeacherTest, DaggerMakesTheLearnerCheaperAmongSearchDrones) {
  auto paths = NearGrid9();
  SearchPolicy search(paths);
  std::vector<Task> tasks;
  for (int k = 0; k < 300; ++k) tasks.push_back(GenerateTask(9, 3, 777, k));
  EvalMetrics m[3];  // untaught, teacher's runs only, DAgger
  for (const int variant : {0, 1, 2}) {
    TrainerConfig c = TeacherConfig(1, 1500);
    if (variant == 0) c.teacher_episodes = 0;
    c.dagger = variant == 2;
    LocalEnvironment env(paths, c.world, c.search);
    Trainer t(paths, c, &env);
    t.Run(nullptr, nullptr, 0);
    auto policies = t.EvaluationPolicies(1);
    std::vector<Policy*> team = {policies[0].get(), &search, &search};
    m[variant] = Evaluate(*paths, t.config().world, tasks, team);
    std::cout << "variant " << variant << ": goal " << m[variant].goal_rate << " cost "
              << m[variant].mean_team_cost << "\n";
    if (variant == 2) {
      EXPECT_GT(t.teacher_stats().dagger_episodes, 500);
    }
  }
  EXPECT_GT(m[2].goal_rate, 0.95);
  EXPECT_LT(m[2].mean_team_cost, 0.98 * m[0].mean_team_cost);
  EXPECT_GT(m[2].goal_rate, m[1].goal_rate + 0.01);
}

}  // namespace
}  // namespace skylane
