// A frozen DqnPolicy rebuilt from weight bytes acts like the network it came from, its weights'
// metadata is checked field by field, its shields keep their promises, and a weights file that is
// a FIFO or a device is refused.
#include "common/learn/dqn_policy.h"

#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/features/encoder.h"
#include "common/learn/dqn.h"
#include "common/learn/dqn_metadata.h"
#include "common/learn/dqn_weights.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "device_inputs.h"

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

TEST(DqnMetadata, CarriesTheDroneBlocks) {
  const std::shared_ptr<const Graph> graph = SmallGraph();
  auto paths = std::make_shared<const ShortestPaths>(graph);
  auto search = std::make_shared<const SearchPolicy>(paths);
  const int n = 4;
  // A frozen policy rebuilds the same input size.
  auto enc = std::make_shared<Encoder>(search, ActionMask::kNeighbors, true, 2);
  Dqn dqn(enc->size(), n, DqnConfig::Default(4));
  const std::string bytes = SerializeNetwork(dqn.net(), PolicyMetadataJson(*enc, 0.0, 0));
  DqnPolicy frozen(bytes, paths);
  EXPECT_EQ(frozen.encoder().layout().drone_blocks, 2);
  EXPECT_EQ(frozen.encoder().size(), enc->size());
}

TEST(DqnPolicy, FromBytesActsLikeTheNetwork) {
  Fixture f;
  auto enc = std::make_shared<Encoder>(f.search, ActionMask::kNeighbors, true);
  DqnConfig c = DqnConfig::Default(4);
  c.input_skip = 0.25;
  c.skip_offset = enc->layout().hint();
  Dqn dqn(enc->size(), 4, c);
  const std::string bytes =
      SerializeNetwork(dqn.net(), PolicyMetadataJson(*enc, c.input_skip, c.skip_offset));
  DqnPolicy frozen(bytes, f.paths);
  const Observation obs = Observe(f.world, 0);
  SparseVector tau;
  std::vector<int> valid;
  enc->Encode(obs, &tau, &valid);
  EXPECT_EQ(frozen.Act(obs), dqn.Greedy(tau, valid));
  // A drone on an edge keeps going; a map of another size is refused.
  EXPECT_EQ(frozen.Act(Observe(f.world, 1)), 1);
  auto other = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 5; ++i) other->AddNode({});
  for (int i = 0; i + 1 < 5; ++i) other->AddEdge(i, i + 1, 1.0);
  EXPECT_THROW(DqnPolicy(bytes, std::make_shared<ShortestPaths>(other)), std::runtime_error);
}

TEST(DqnMetadata, UntrustedEncoderFieldsAreTypeAndRangeChecked) {
  Fixture f;
  auto error_of = [&](const std::string& meta) -> std::string {
    try {
      EncoderFromMetadata(meta, f.paths, "w.weights");
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of(R"({"encoder":"tau-v1","num_nodes":4})"), "");
  // 6.9e67 once reached an int conversion; 0.9 and "4" were read as other numbers or threw
  // exceptions of another kind.
  for (const char* n : {"6.9e67", "0.9", "\"4\"", "-1", "99999999999999999999"}) {
    const std::string err = error_of(std::string(R"({"encoder":"tau-v1","num_nodes":)") + n + "}");
    EXPECT_NE(err.find("w.weights: metadata \"num_nodes\" must be an integer"), std::string::npos)
        << n << ": " << err;
  }
  EXPECT_NE(error_of(R"({"encoder":5})").find("metadata \"encoder\" must be a string"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"encoder":"tau-v1","num_nodes":4,"vanish_at_goal":1})")
                .find("\"vanish_at_goal\" must be true or false"),
            std::string::npos);
  EXPECT_NE(error_of("[1]").find("metadata must be a JSON object"), std::string::npos);
}

}  // namespace
}  // namespace skylane

namespace skylane {
namespace {

// An untrained network (seed 5) on near-grid9 with a weak pull toward the search module (skip
// 0.05), so it deviates often, and a way to fly it: Fly() runs 150 seeded 3-drone tasks with the
// given policies and counts the collisions and the deviations from the search module (of every
// drone, or of drone 0 only).
struct UntrainedNetwork {
  explicit UntrainedNetwork(ActionMask mask)
      : map(LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json")),
        paths(std::make_shared<const ShortestPaths>(map.graph)),
        search(std::make_shared<SearchPolicy>(paths)),
        enc(std::make_shared<Encoder>(search, mask, true)),
        dqn(enc->size(), map.graph->NumNodes(), Config(map)),
        offset(enc->layout().hint()),
        world(map.graph, WorldConfig{.max_steps = DefaultMaxSteps(*paths)}) {}
  static DqnConfig Config(const Map& m) {
    DqnConfig c = DqnConfig::Default(m.graph->NumNodes());
    c.seed = 5;
    return c;
  }
  std::string Bytes(bool shield, int lookahead = 0) const {
    return SerializeNetwork(dqn.net(), PolicyMetadataJson(*enc, skip, offset, shield, lookahead));
  }
  void Fly(const std::vector<Policy*>& policies, bool every_drone, int* collisions,
           int* deviations) {
    *collisions = 0;
    *deviations = 0;
    std::vector<NodeId> actions(3);
    for (uint64_t k = 0; k < 150; ++k) {
      world.Reset(GenerateTask(map.graph->NumNodes(), 3, 2, k));
      while (!world.done()) {
        for (int i = 0; i < 3; ++i) {
          const Observation obs = Observe(world, i);
          actions[i] = policies[i]->Act(obs);
          const DroneState& d = world.drones()[i];
          if ((every_drone || i == 0) && d.Active() && !d.pos.OnEdge() &&
              actions[i] != search->JointActions(obs)[i]) {
            ++*deviations;
          }
        }
        *collisions += world.Step(actions).collisions;
      }
    }
  }

  Map map;
  std::shared_ptr<const ShortestPaths> paths;
  std::shared_ptr<SearchPolicy> search;
  std::shared_ptr<Encoder> enc;
  Dqn dqn;
  double skip = 0.05;
  int offset;
  World world;
};

// Every drone flies the same untrained network. The shield must remove (nearly) all the
// collisions its deviations cause, still deviate where it is safe, and round-trip through the
// bytes.
TEST(DqnPolicyShield, DeviationsOnlyWhereNoOtherDroneCanBe) {
  UntrainedNetwork u(ActionMask::kUnblocked);
  auto run = [&](bool shield, int* collisions, int* deviations) {
    const std::string bytes = u.Bytes(shield);
    std::vector<std::unique_ptr<DqnPolicy>> drones;
    for (int i = 0; i < 3; ++i) drones.push_back(std::make_unique<DqnPolicy>(bytes, u.paths));
    EXPECT_EQ(drones[0]->shield(), shield);
    u.Fly({drones[0].get(), drones[1].get(), drones[2].get()}, true, collisions, deviations);
  };
  int plain_collisions = 0, plain_dev = 0, shield_collisions = 0, shield_dev = 0;
  run(false, &plain_collisions, &plain_dev);
  run(true, &shield_collisions, &shield_dev);
  std::cout << "plain: " << plain_collisions << " collisions, " << plain_dev
            << " deviations; shielded: " << shield_collisions << " collisions, " << shield_dev
            << " deviations\n";
  EXPECT_GT(plain_collisions, 10);  // the untrained deviations do collide
  EXPECT_LE(shield_collisions * 10, plain_collisions);
  EXPECT_GT(shield_dev, 1000);  // it still leaves the search module's choice where it is safe
}

}  // namespace
}  // namespace skylane

namespace skylane {
namespace {

// Drone 0 flies the untrained network among two search drones (MARL-SA's round 1). The
// lookahead shield steps the world ahead from each observation; among search drones that model is
// exact, so it removes the deviations' collisions (at most the search module's own remain), keeps
// more deviations than the nearby shield does, and its horizon round-trips through the weights'
// metadata.
TEST(DqnPolicyShield, LookaheadKeepsDeviationsThatStaySafeAmongSearchDrones) {
  UntrainedNetwork u(ActionMask::kNeighbors);
  SearchPolicy s1(u.paths), s2(u.paths);
  // mode 0: no shield, 1: the nearby shield, 2: lookahead 8 steps, 3: drone 0 on search too,
  // 4: every drone flies the lookahead copy, 5: every drone flies the unshielded network.
  auto run = [&](int mode, int* collisions, int* deviations) {
    const bool lookahead = mode == 2 || mode == 4;
    const std::string bytes = u.Bytes(mode == 1, lookahead ? 8 : 0);
    DqnPolicy learner(bytes, u.paths), copy1(bytes, u.paths), copy2(bytes, u.paths);
    EXPECT_EQ(learner.shield_lookahead(), lookahead ? 8 : 0);
    SearchPolicy s0(u.paths);
    std::vector<Policy*> policies = {mode == 3 ? static_cast<Policy*>(&s0) : &learner, &s1, &s2};
    if (mode >= 4) policies = {&learner, &copy1, &copy2};
    u.Fly(policies, false, collisions, deviations);
  };
  int col[6], dev[6];
  for (int mode = 0; mode < 6; ++mode) run(mode, &col[mode], &dev[mode]);
  std::cout << "collisions / deviations of drone 0: plain " << col[0] << " / " << dev[0]
            << ", nearby " << col[1] << " / " << dev[1] << ", lookahead " << col[2] << " / "
            << dev[2] << ", search " << col[3] << " / " << dev[3] << "; team of lookahead copies "
            << col[4] << " / " << dev[4] << ", unshielded team " << col[5] << " / " << dev[5]
            << "\n";
  // A team of lookahead copies: each checks its deviation against the choices of the drones
  // before it, so together they stay as safe as the search module.
  EXPECT_GT(col[5], 10);
  EXPECT_LE(col[4], col[3] + 1);
  EXPECT_GT(dev[4], 300);
  EXPECT_GT(col[0], 10);  // the untrained deviations do collide
  EXPECT_LE(col[2], col[3] + 1);
  EXPECT_GT(dev[2], 300);
  EXPECT_GT(dev[2], dev[1]);
}

// --weights /dev/zero read for 8 s; a FIFO hung. Both are refused at once, naming the file.
TEST(WeightsFile, AFifoOrDeviceIsRefusedWithoutReading) {
  testing_support::ExpectDevicesAndFifosRefused(
      "weights-fifo", "weights file", [](const std::string& path) { ReadWeightsFile(path); });
}

}  // namespace
}  // namespace skylane
