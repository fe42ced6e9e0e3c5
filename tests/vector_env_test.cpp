// Tests of the batched environment: VectorEnv against lone Worlds, autoreset, send/recv, the
// observation arrays and the thread pool.
#include "common/env/vector_env.h"

#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "common/core/rng.h"
#include "common/core/rules.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/env/observation.h"
#include "common/env/thread_pool.h"
#include "common/paths/shortest_paths.h"

namespace skylane {
namespace {

// A 3x3 grid, node r*3+c at (c, r); the middle row's edges take 2 steps.
std::shared_ptr<Graph> Grid() {
  auto g = std::make_shared<Graph>(1.0);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) g->AddNode(Node{"", double(c), double(r)});
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const int v = r * 3 + c;
      if (c + 1 < 3) g->AddEdge(v, v + 1, r == 1 ? 2.0 : 1.0);
      if (r + 1 < 3) g->AddEdge(v, v + 3, 1.0);
    }
  }
  return g;
}

// A path of 4 nodes.
std::shared_ptr<Graph> Line4() {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode(Node{"", double(i), 0.0});
  for (int i = 0; i + 1 < 4; ++i) g->AddEdge(i, i + 1, 1.0);
  return g;
}

WorldSpec Spec(std::shared_ptr<const Graph> g, int drones, uint64_t seed, int max_steps = 20) {
  WorldSpec s;
  s.graph = std::move(g);
  s.num_drones = drones;
  s.config.max_steps = max_steps;
  s.seed = seed;
  return s;
}

// A random legal action per slot from the env's current masks.
std::vector<int32_t> RandomActions(const VectorEnv& env, Rng* rng) {
  const VectorRows& r = env.rows();
  std::vector<int32_t> out(static_cast<size_t>(env.num_envs()) * env.max_drones(), 0);
  for (size_t slot = 0; slot < out.size(); ++slot) {
    std::vector<int32_t> legal;
    for (int v = 0; v < env.max_nodes(); ++v) {
      if (r.mask[slot * env.max_nodes() + v]) legal.push_back(v);
    }
    if (!legal.empty()) out[slot] = legal[rng->Uniform(legal.size())];
  }
  return out;
}

TEST(VectorEnv, EveryWorldStepsLikeALoneWorldAcrossEpisodes) {
  auto grid = Grid();
  VectorEnvConfig config;
  config.num_threads = 2;
  VectorEnv env({Spec(grid, 3, 7), Spec(grid, 2, 8), Spec(Line4(), 1, 9)}, config);
  ASSERT_EQ(env.max_drones(), 3);
  ASSERT_EQ(env.max_nodes(), 9);
  env.Reset(100);
  // The lone copies: world i has seed 100 + i, episode k the task GenerateTask(|V|, N, seed, k).
  std::vector<World> lone;
  std::vector<int> episode(3, 0);
  for (int i = 0; i < 3; ++i) {
    lone.emplace_back(env.world(i).graph_ptr(), env.world(i).config());
    lone[i].Reset(GenerateTask(lone[i].graph().NumNodes(), env.world(i).NumDrones(), 100 + i, 0));
  }
  Rng rng(3);
  int episodes_ended = 0;
  for (int t = 0; t < 400; ++t) {
    const std::vector<int32_t> actions = RandomActions(env, &rng);
    std::vector<bool> was_done(3);
    for (int i = 0; i < 3; ++i) was_done[i] = lone[i].done();
    env.Step(actions.data());
    const VectorRows& r = env.rows();
    for (int i = 0; i < 3; ++i) {
      World& w = lone[i];
      if (was_done[i]) {  // next-step autoreset: this step started the next episode
        ++episode[i];
        w.Reset(GenerateTask(w.graph().NumNodes(), w.NumDrones(), 100 + i, episode[i]));
        EXPECT_TRUE(r.first[i]);
        EXPECT_FLOAT_EQ(r.team_reward[i], 0.0f);
      } else {
        std::vector<NodeId> a(w.NumDrones());
        for (int d = 0; d < w.NumDrones(); ++d) a[d] = actions[i * 3 + d];
        const StepResult s = w.Step(a);
        EXPECT_FALSE(r.first[i]);
        EXPECT_FLOAT_EQ(r.team_reward[i], static_cast<float>(s.team_reward));
        for (int d = 0; d < w.NumDrones(); ++d) {
          EXPECT_FLOAT_EQ(r.reward[i * 3 + d], static_cast<float>(s.rewards[d]));
        }
        if (w.done()) ++episodes_ended;
      }
      ASSERT_EQ(env.world(i).drones().size(), w.drones().size());
      for (int d = 0; d < w.NumDrones(); ++d) {
        EXPECT_EQ(env.world(i).drones()[d].pos, w.drones()[d].pos) << "world " << i << " t " << t;
        EXPECT_EQ(env.world(i).drones()[d].status, w.drones()[d].status);
      }
      EXPECT_EQ(r.episode[i], episode[i]);
      EXPECT_EQ(r.done[i] != 0, w.done());
      EXPECT_EQ(r.step[i], w.step());
      EXPECT_EQ(r.team_cost[i], w.team_cost());
    }
  }
  EXPECT_GT(episodes_ended, 20);
}

TEST(VectorEnv, FlagsMasksAndPaddingSlots) {
  VectorEnv env({Spec(Grid(), 3, 1), Spec(Line4(), 1, 2)});
  env.Reset(5);
  const VectorRows& r = env.rows();
  // World 1 has one drone: slots 1 and 2 are padding, inactive and terminated, all zeros.
  for (int d = 1; d < 3; ++d) {
    const size_t slot = 3 + d;
    EXPECT_FALSE(r.active[slot]);
    EXPECT_TRUE(r.terminated[slot]);
    for (int v = 0; v < env.max_nodes(); ++v) EXPECT_EQ(r.mask[slot * 9 + v], 0);
    for (int k = 0; k < env.obs_size(); ++k) EXPECT_EQ(r.obs[slot * env.obs_size() + k], 0.0f);
  }
  // Every real drone's mask is LegalActionMask, padded with zeros past the map's nodes.
  for (int i = 0; i < 2; ++i) {
    const World& w = env.world(i);
    for (int d = 0; d < w.NumDrones(); ++d) {
      const size_t slot = i * 3 + d;
      EXPECT_TRUE(r.active[slot]);
      EXPECT_FALSE(r.terminated[slot] || r.truncated[slot]);
      const std::vector<bool> legal = LegalActionMask(w.graph(), w.drones()[d]);
      for (int v = 0; v < env.max_nodes(); ++v) {
        const bool expect = v < w.graph().NumNodes() && legal[v];
        EXPECT_EQ(r.mask[slot * 9 + v] != 0, expect) << "world " << i << " drone " << d;
      }
    }
  }
  EXPECT_TRUE(r.first[0] && r.first[1]);
  // Everyone waits: the episode truncates at max_steps with per-drone truncation flags.
  std::vector<int32_t> wait(6, 0);
  for (int t = 0; t < 20; ++t) {
    for (int i = 0; i < 2; ++i) {
      for (int d = 0; d < env.world(i).NumDrones(); ++d) {
        wait[i * 3 + d] = env.world(i).drones()[d].pos.node;
      }
    }
    env.Step(wait.data());
  }
  EXPECT_TRUE(r.done[0] && r.done[1]);
  EXPECT_TRUE(r.truncated[0] && r.truncated[1] && r.truncated[2] && r.truncated[3]);
  EXPECT_FALSE(r.active[0]);
  EXPECT_EQ(r.step[0], 20);
  env.Step(wait.data());  // autoreset
  EXPECT_TRUE(r.first[0]);
  EXPECT_EQ(r.episode[0], 1);
  EXPECT_FALSE(r.truncated[0]);
  EXPECT_TRUE(r.active[0]);
}

TEST(VectorEnv, SendRecvReturnsBatchesAndMatchesSynchronousSteps) {
  auto grid = Grid();
  std::vector<WorldSpec> specs;
  for (int i = 0; i < 6; ++i) specs.push_back(Spec(grid, 2, 0));
  VectorEnvConfig async_config;
  async_config.num_threads = 2;
  async_config.batch_size = 2;
  VectorEnv a(specs, async_config);
  VectorEnv s(specs, VectorEnvConfig{});
  a.Reset(11);
  s.Reset(11);
  EXPECT_THROW(a.Recv(), std::logic_error);
  Rng rng(4);
  for (int t = 0; t < 50; ++t) {
    const std::vector<int32_t> actions = RandomActions(s, &rng);
    s.Step(actions.data());
    std::vector<int32_t> ids = {0, 1, 2, 3, 4, 5};
    a.Send(actions.data(), ids.data(), 6);
    EXPECT_THROW(a.Send(actions.data(), ids.data(), 1), std::invalid_argument);  // busy
    std::set<int32_t> got;
    for (int b = 0; b < 3; ++b) {
      const std::vector<int32_t> batch = a.Recv();
      ASSERT_EQ(batch.size(), 2u);
      got.insert(batch.begin(), batch.end());
    }
    EXPECT_EQ(got.size(), 6u);
    EXPECT_EQ(a.rows().obs, s.rows().obs);
    EXPECT_EQ(a.rows().mask, s.rows().mask);
    EXPECT_EQ(a.rows().reward, s.rows().reward);
    EXPECT_EQ(a.rows().episode, s.rows().episode);
  }
  std::vector<int32_t> bad = {6};
  std::vector<int32_t> row(2, 0);
  EXPECT_THROW(a.Send(row.data(), bad.data(), 1), std::invalid_argument);
  // Fewer worlds in flight than batch_size: Recv returns those.
  std::vector<int32_t> one = {3};
  a.Send(row.data(), one.data(), 1);
  EXPECT_EQ(a.Recv(), std::vector<int32_t>{3});
}

// One thread, two threads that step small batches on the caller (the default), and two and three
// threads that always hand slices to workers (parallel_min_us 0) give the same rows.
TEST(VectorEnv, OneAndTwoThreadsGiveTheSameRows) {
  auto grid = Grid();
  std::vector<WorldSpec> specs;
  for (int i = 0; i < 9; ++i) specs.push_back(Spec(grid, 1 + i % 3, 0));
  VectorEnvConfig two, two_parallel, three_parallel;
  two.num_threads = two_parallel.num_threads = 2;
  three_parallel.num_threads = 3;
  two_parallel.parallel_min_us = three_parallel.parallel_min_us = 0.0;
  VectorEnv a(specs, VectorEnvConfig{}), b(specs, two), c(specs, two_parallel),
      d(specs, three_parallel);
  for (VectorEnv* e : {&a, &b, &c, &d}) e->Reset(3);
  Rng rng(9);
  for (int t = 0; t < 100; ++t) {
    const std::vector<int32_t> actions = RandomActions(a, &rng);
    for (VectorEnv* e : {&a, &b, &c, &d}) {
      e->Step(actions.data());
      ASSERT_EQ(a.rows().obs, e->rows().obs);
      ASSERT_EQ(a.rows().terminated, e->rows().terminated);
      ASSERT_EQ(a.rows().truncated, e->rows().truncated);
      ASSERT_EQ(a.rows().reward, e->rows().reward);
    }
  }
}

TEST(VectorEnv, RejectsBadWorlds) {
  EXPECT_THROW(VectorEnv({}), std::invalid_argument);
  EXPECT_THROW(VectorEnv({Spec(Line4(), 5, 1)}), std::invalid_argument);
  EXPECT_THROW(VectorEnv({Spec(nullptr, 1, 1)}), std::invalid_argument);
}

TEST(ObservationEncoder, FeaturesPutTheObserverFirstAndStayInTheUnitBox) {
  auto grid = Grid();
  ObservationEncoder enc(grid, ObservationMode::kFeatures, 4);
  EXPECT_EQ(enc.size(), 4 * kFeaturesPerDrone);
  World w(grid);
  w.Reset(Task{{0, 8, 4}, {2, 6, 5}});
  w.Step({1, 7, 5});  // drone 2 starts the 2-step edge 4->5
  std::vector<float> obs(enc.size());
  enc.Write(w.drones(), 2, w.step(), obs.data());
  EXPECT_EQ(obs[kFeatureActive], 1.0f);
  EXPECT_EQ(obs[kFeatureOnEdge], 1.0f);
  EXPECT_FLOAT_EQ(obs[kFeatureProgress], 0.5f);
  EXPECT_FLOAT_EQ(obs[kFeatureX], 0.75f);  // halfway from x=1 to x=2, box [0, 2]
  EXPECT_FLOAT_EQ(obs[kFeatureY], 0.5f);
  EXPECT_FLOAT_EQ(obs[kFeatureGoalX], 1.0f);
  // The second slot is drone 0 (now AT node 1, goal 2: one step left), then drone 1, then padding.
  const float* slot0 = obs.data() + kFeaturesPerDrone;
  EXPECT_FLOAT_EQ(slot0[kFeatureX], 0.5f);
  EXPECT_FLOAT_EQ(slot0[kFeatureY], 0.0f);
  EXPECT_GT(slot0[kFeatureDistance], 0.0f);
  EXPECT_LT(slot0[kFeatureDistance], obs[kFeatureDistance] + 1.0f);
  for (int k = 3 * kFeaturesPerDrone; k < enc.size(); ++k) EXPECT_EQ(obs[k], 0.0f);
  for (float x : obs) {
    EXPECT_GE(x, 0.0f);
    EXPECT_LE(x, 1.0f);
  }
  EXPECT_THROW(ObservationEncoder(grid, ObservationMode::kFeatures, 0), std::invalid_argument);
  EXPECT_THROW(ParseObservationMode("pixels"), std::invalid_argument);
}

TEST(ObservationEncoder, TauIsTheDenseEncoderVector) {
  auto grid = Grid();
  ObservationEncoder enc(grid, ObservationMode::kTau, 3);
  EXPECT_EQ(enc.size(), 5 * 9 + 81);
  World w(grid);
  w.Reset(Task{{0, 8}, {2, 6}});
  std::vector<float> obs(enc.size());
  enc.Write(w.drones(), 0, 0, obs.data());
  EXPECT_EQ(obs[9 + 0], 1.0f);           // one-hot own start
  EXPECT_EQ(obs[18 + 2], 1.0f);          // one-hot own goal
  EXPECT_EQ(obs[27 + 0 * 9 + 2], 1.0f);  // task cells
  EXPECT_EQ(obs[27 + 8 * 9 + 6], 1.0f);
  EXPECT_EQ(obs[27 + 81 + 0], 1.0f);      // own position
  EXPECT_EQ(obs[27 + 81 + 9 + 8], 1.0f);  // the other drone
}

TEST(ThreadPool, ParallelForRunsEveryIndexOnceAndRethrows) {
  ThreadPool pool(2, 0);
  std::vector<std::atomic<int>> hits(1000);
  pool.ParallelFor(1000, [&](int i) { hits[i].fetch_add(1); });
  for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  EXPECT_THROW(pool.ParallelFor(10,
                                [](int i) {
                                  if (i == 7) throw std::runtime_error("seven");
                                }),
               std::runtime_error);
  std::atomic<int> jobs{0};
  for (int i = 0; i < 50; ++i) pool.Submit([&] { jobs.fetch_add(1); });
  while (jobs.load() < 50) std::this_thread::yield();
  ThreadPool none(0);
  int ran = 0;
  none.Submit([&] { ++ran; });
  EXPECT_EQ(ran, 1);
}

// A starter that fails at the `fail_at`-th thread, as std::thread does when the address space or
// the process limit runs out; it counts the workers that ran to their end.
struct FailingStarter {
  int fail_at;
  std::shared_ptr<std::atomic<int>> calls = std::make_shared<std::atomic<int>>(0);
  std::shared_ptr<std::atomic<int>> finished = std::make_shared<std::atomic<int>>(0);
  std::thread operator()(std::function<void()> body) const {
    if (++*calls == fail_at) {
      throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again),
                              "injected");
    }
    return std::thread([body = std::move(body), finished = finished] {
      body();
      ++*finished;
    });
  }
};

// VectorEnv(2, num_threads=1000) under an address-space cap hung in ThreadPool's cleanup
// (a condition variable destroyed under its waiting workers).
TEST(ThreadPool, AThreadThatCannotStartThrowsAndTheStartedOnesAreJoined) {
  const FailingStarter start{3};
  try {
    ThreadPool pool(8, 0, start);
    FAIL() << "expected std::system_error";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code(), std::errc::resource_unavailable_try_again);
    EXPECT_NE(std::string(e.what()).find("cannot start worker thread 3 of 8"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(start.calls->load(), 3);
  EXPECT_EQ(start.finished->load(), 2);  // both started workers returned before the throw ended
}

TEST(VectorEnv, ConstructionFailsCleanlyWhenAThreadCannotStart) {
  VectorEnvConfig config;
  config.num_threads = 4;
  const FailingStarter start{2};
  config.start_thread = start;
  EXPECT_THROW(VectorEnv({Spec(Grid(), 2, 1), Spec(Grid(), 2, 2)}, config), std::system_error);
  EXPECT_EQ(start.finished->load(), 1);
  config.start_thread = {};
  VectorEnv env({Spec(Grid(), 2, 1), Spec(Grid(), 2, 2)}, config);
  EXPECT_EQ(env.num_threads(), 4);
}

}  // namespace
}  // namespace skylane
