// Tests of the learner's input τ: every block's layout on a hand-made situation, the masks and the
// drone blocks (the frozen DqnPolicy built on it is tests/dqn_policy_test.cpp).
#include "common/features/encoder.h"

#include <gtest/gtest.h>

#include <map>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/paths/shortest_paths.h"

namespace skylane {
namespace {

// 0 -1- 1 -3- 2 -1- 3, plus 1 -1- 3: a short line with a long middle edge and a shortcut.
std::shared_ptr<const Graph> SmallGraph() {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode({});
  g->AddEdge(0, 1, 1.0);
  g->AddEdge(1, 2, 3.0);
  g->AddEdge(2, 3, 1.0);
  g->AddEdge(1, 3, 1.0);
  return g;
}

std::map<int, float> Entries(const SparseVector& v) {
  std::map<int, float> m;
  for (int k = 0; k < v.nnz(); ++k) {
    EXPECT_TRUE(k == 0 || v.index[k] > v.index[k - 1]) << "indices must increase";
    m[static_cast<int>(v.index[k])] = v.value[k];
  }
  return m;
}

struct Fixture {
  std::shared_ptr<const Graph> graph = SmallGraph();
  std::shared_ptr<const ShortestPaths> paths = std::make_shared<ShortestPaths>(graph);
  std::shared_ptr<const SearchPolicy> search = std::make_shared<SearchPolicy>(paths);
  World world{graph, {}};
  Fixture() {
    // Drone 0: 0 -> 3. Drone 1: 2 -> 0, and after one step it is on edge 2->1 (1 of 3 steps).
    world.Reset(Task{{0, 2}, {3, 0}});
    world.Step({0, 1});
  }
};

TEST(EncoderTest, LayoutOfEveryBlock) {
  Fixture f;
  Encoder enc(f.search, ActionMask::kNeighbors, /*search_hint=*/true);
  const EncoderLayout& L = enc.layout();
  const int n = 4;
  EXPECT_EQ(L.coll(), 0);
  EXPECT_EQ(L.start(), n);
  EXPECT_EQ(L.goal(), 2 * n);
  EXPECT_EQ(L.tasks(), 3 * n);
  EXPECT_EQ(L.self(), 3 * n + n * n);
  EXPECT_EQ(L.others(), 4 * n + n * n);
  EXPECT_EQ(L.hint(), 5 * n + n * n);
  EXPECT_EQ(enc.size(), 6 * n + n * n);
  EXPECT_EQ(Encoder(f.search, ActionMask::kNone).size(), 5 * n + n * n);

  ASSERT_TRUE(f.world.drones()[1].pos.OnEdge());
  const Observation obs = Observe(f.world, 0);
  SparseVector tau;
  std::vector<int> valid;
  std::vector<double> coll;
  enc.Encode(obs, &tau, &valid, &coll);
  const auto e = Entries(tau);
  std::map<int, float> expected;
  // coll(V) + 1, exactly the search module's values shifted (zeros omitted).
  const std::vector<double> want_coll = f.search->Coll(obs);
  EXPECT_EQ(coll, want_coll);
  for (int v = 0; v < n; ++v) {
    if (want_coll[v] + 1.0 != 0.0) expected[L.coll() + v] = static_cast<float>(want_coll[v] + 1.0);
  }
  expected[L.start() + 0] = 1.0f;                 // own start 0
  expected[L.goal() + 3] = 1.0f;                  // own goal 3
  expected[L.tasks() + 0 * n + 3] = 1.0f;         // drone 0: 0 -> 3
  expected[L.tasks() + 2 * n + 0] = 1.0f;         // drone 1: 2 -> 0
  expected[L.self() + 0] = 1.0f;                  // AT node 0
  expected[L.others() + 2] = 1.0f - 1.0f / 3.0f;  // ON 2->1 after 1 of 3 steps
  expected[L.others() + 1] = 1.0f / 3.0f;
  expected[L.hint() + f.search->JointActions(obs)[0]] = 1.0f;
  ASSERT_EQ(e.size(), expected.size());
  for (const auto& [i, x] : expected) {
    ASSERT_TRUE(e.count(i)) << "missing entry " << i;
    EXPECT_NEAR(e.at(i), x, 1e-6) << "entry " << i;
  }
  // Node 1 (0's on-path neighbour toward 3) is reserved by drone 1 flying toward it: blocked,
  // coll -1, so no τ entry; waiting at 0 is the only unblocked choice.
  EXPECT_EQ(want_coll[1], -1.0);
  EXPECT_EQ(e.count(L.coll() + 1), 0u);
  EXPECT_EQ(f.search->JointActions(obs)[0], 0);
  // Neighbour mask: wait at 0 or go to 1.
  EXPECT_EQ(valid, (std::vector<int>{0, 1}));
}

TEST(EncoderTest, DroneOnEdgeAndMasks) {
  Fixture f;
  const Observation obs = Observe(f.world, 1);
  SparseVector tau;
  std::vector<int> valid;
  Encoder enc(f.search, ActionMask::kNeighbors);
  enc.Encode(obs, &tau, &valid);
  const auto e = Entries(tau);
  const EncoderLayout& L = enc.layout();
  EXPECT_NEAR(e.at(L.self() + 2), 2.0f / 3.0f, 1e-6);
  EXPECT_NEAR(e.at(L.self() + 1), 1.0f / 3.0f, 1e-6);
  EXPECT_FLOAT_EQ(e.at(L.others() + 0), 1.0f);
  EXPECT_EQ(valid, (std::vector<int>{1}));  // on an edge: only forward
  Encoder none(f.search, ActionMask::kNone);
  none.Encode(Observe(f.world, 0), &tau, &valid);
  EXPECT_TRUE(valid.empty());
  EXPECT_THROW(ParseActionMask("all"), std::invalid_argument);
}

// Drone blocks: each other drone's position and goal in a block of its own, in id order after the
// observing drone (wrapping around), appended after every other block; zero once it is inactive;
// kept in the weights' metadata so a frozen policy rebuilds the same τ.
TEST(EncoderTest, DroneBlocksKeepWhichDroneIsWhere) {
  const std::shared_ptr<const Graph> graph = SmallGraph();
  auto paths = std::make_shared<const ShortestPaths>(graph);
  auto search = std::make_shared<const SearchPolicy>(paths);
  World world(graph, {});
  // Drone 0: 0 -> 3, drone 1: 2 -> 0 (then on 2->1, 1 of 3 steps), drone 2: 3 -> 1 (waits).
  world.Reset(Task{{0, 2, 3}, {3, 0, 1}});
  world.Step({0, 1, 3});
  const int n = 4;
  Encoder plain(search, ActionMask::kNeighbors, true);
  Encoder enc(search, ActionMask::kNeighbors, true, 2);
  const EncoderLayout& L = enc.layout();
  EXPECT_EQ(L.drones(), plain.size());
  EXPECT_EQ(enc.size(), plain.size() + 2 * 2 * n);
  EXPECT_EQ(L.drone_goal(0), L.drone_position(0) + n);
  EXPECT_EQ(L.drone_position(1), L.drone_position(0) + 2 * n);
  SparseVector a, b;
  std::vector<int> va, vb;
  // Seen from drone 2: block 0 is drone 0 (AT 0, goal 3), block 1 is drone 1 (ON 2->1, goal 0).
  plain.Encode(Observe(world, 2), &a, &va);
  enc.Encode(Observe(world, 2), &b, &vb);
  EXPECT_EQ(va, vb);
  const auto e = Entries(b);
  for (const auto& [i, x] : Entries(a)) EXPECT_FLOAT_EQ(e.at(i), x) << "entry " << i;
  std::map<int, float> extra;
  for (const auto& [i, x] : e) {
    if (i >= L.drones()) extra[i] = x;
  }
  const std::map<int, float> want = {{L.drone_position(0) + 0, 1.0f},
                                     {L.drone_goal(0) + 3, 1.0f},
                                     {L.drone_position(1) + 2, 2.0f / 3.0f},
                                     {L.drone_position(1) + 1, 1.0f / 3.0f},
                                     {L.drone_goal(1) + 0, 1.0f}};
  ASSERT_EQ(extra.size(), want.size());
  for (const auto& [i, x] : want) EXPECT_NEAR(extra.at(i), x, 1e-6) << "entry " << i;
  // Seen from drone 0, block 0 is drone 1 and block 1 is drone 2 (AT 3, goal 1).
  enc.Encode(Observe(world, 0), &b, &vb);
  const auto e0 = Entries(b);
  EXPECT_NEAR(e0.at(L.drone_goal(0) + 0), 1.0f, 1e-6);
  EXPECT_NEAR(e0.at(L.drone_position(1) + 3), 1.0f, 1e-6);
  EXPECT_NEAR(e0.at(L.drone_goal(1) + 1), 1.0f, 1e-6);
  // With one drone fewer than blocks, the missing drone's block stays empty.
  World two(graph, {});
  two.Reset(Task{{0, 2}, {3, 0}});
  enc.Encode(Observe(two, 0), &b, &vb);
  for (const auto& [i, x] : Entries(b)) EXPECT_LT(i, L.drone_position(1)) << "entry " << i;
  EXPECT_THROW(Encoder(search, ActionMask::kNeighbors, true, kMaxDroneBlocks + 1),
               std::invalid_argument);
}

}  // namespace
}  // namespace skylane
