// DrpEncoder: τ under DRP rules places a mid-edge drone on its edge with the share it has flown
// (skylane's τ puts it at its start node), keeps drones pinned at their goal on the map, and
// reads one world only.
#include "common/features/drp_encoder.h"

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <stdexcept>

#include "common/core/world.h"
#include "common/drp/drp_map.h"
#include "common/drp/drp_rules.h"
#include "common/drp/world_factory.h"
#include "common/features/encoder.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/search_policy.h"

namespace skylane {
namespace {

struct DrpFixture {
  Map map = LoadDrpMapNamed(std::string(SKYLANE_SOURCE_DIR) + "/maps/drp", "map_3x3");
  std::shared_ptr<const ShortestPaths> paths = std::make_shared<ShortestPaths>(map.graph);
  World world = MakeWorld(map.graph, WorldConfig{.rules = RuleSetKind::kDrp});
  std::shared_ptr<const SearchPolicy> search = [this] {
    SearchConfig c;
    c.vanish_at_goal = false;
    return std::make_shared<SearchPolicy>(paths, c);
  }();
};

// The entries of τ in [offset, offset + n) as node -> value.
std::map<int, float> Block(const SparseVector& tau, int offset, int n) {
  std::map<int, float> out;
  for (int k = 0; k < tau.nnz(); ++k) {
    const int i = static_cast<int>(tau.index[k]);
    if (i >= offset && i < offset + n) out[i - offset] = tau.value[k];
  }
  return out;
}

TEST(DrpEncoderTest, MidEdgeDroneIsOnItsEdgeWithItsShareFlown) {
  DrpFixture f;
  const NodeId a = 0;
  const NodeId b = f.map.graph->Neighbors(a).front().node;
  ASSERT_GE(f.map.graph->edge(f.map.graph->FindEdge(a, b)).steps, 2);  // a move lands mid-edge
  f.world.Reset(Task{{a, 8}, {b, 6}});
  const NodeId wait = 8;
  f.world.Step({b, wait});
  ASSERT_TRUE(f.world.drones()[0].pos.OnEdge());
  const double share = DrpEncoder::Fraction(*DrpEpisodeOf(f.world), 0);
  ASSERT_GT(share, 0.0);
  ASSERT_LT(share, 1.0);

  const DrpEncoder drp(f.search, ActionMask::kNeighbors, true, 0, &f.world);
  const Encoder tau(f.search, ActionMask::kNeighbors, true, 0);
  ASSERT_EQ(drp.size(), tau.size());
  const int n = f.map.graph->NumNodes();
  SparseVector x, y;
  std::vector<int> valid;
  const Observation me = Observe(f.world, 0);
  drp.Encode(me, &x, &valid);
  tau.Encode(me, &y, &valid);
  const auto self = Block(x, drp.layout().self(), n);
  ASSERT_EQ(self.size(), 2u);
  EXPECT_NEAR(self.at(a), 1.0 - share, 1e-6);
  EXPECT_NEAR(self.at(b), share, 1e-6);
  // skylane's τ reads steps flown, which the DRP mirror does not carry: it puts the drone at a.
  const auto old_self = Block(y, tau.layout().self(), n);
  EXPECT_EQ(old_self.size(), 1u);
  EXPECT_EQ(old_self.count(a), 1u);
  // Drone 1 sees drone 0 on the same edge, with the same share.
  drp.Encode(Observe(f.world, 1), &x, &valid);
  const auto others = Block(x, drp.layout().others(), n);
  EXPECT_NEAR(others.at(a), 1.0 - share, 1e-6);
  EXPECT_NEAR(others.at(b), share, 1e-6);
  EXPECT_STREQ(drp.name(), "drp-tau-v1");
  EXPECT_EQ(drp.rules(), RuleSetKind::kDrp);
}

TEST(DrpEncoderTest, DroneAtItsGoalStaysOnTheMap) {
  DrpFixture f;
  const NodeId a = 0;
  const NodeId b = f.map.graph->Neighbors(a).front().node;
  f.world.Reset(Task{{a, 8}, {b, 6}});
  while (f.world.drones()[0].status != DroneStatus::kArrived) {
    ASSERT_FALSE(f.world.done());
    f.world.Step({b, 8});
  }
  const DrpEncoder drp(f.search, ActionMask::kNeighbors, true, 0, &f.world);
  SparseVector x;
  std::vector<int> valid;
  drp.Encode(Observe(f.world, 1), &x, &valid);
  const auto others = Block(x, drp.layout().others(), f.map.graph->NumNodes());
  ASSERT_EQ(others.size(), 1u);  // pinned at b, and it still collides there
  EXPECT_FLOAT_EQ(others.at(b), 1.0f);
}

TEST(DrpEncoderTest, ReadsItsOwnWorldOnly) {
  DrpFixture f;
  DrpFixture other;
  f.world.Reset(Task{{0, 8}, {2, 6}});
  other.world.Reset(Task{{0, 8}, {2, 6}});
  const DrpEncoder drp(f.search, ActionMask::kNeighbors, true, 0, &f.world);
  SparseVector x;
  std::vector<int> valid;
  EXPECT_THROW(drp.Encode(Observe(other.world, 0), &x, &valid), std::logic_error);
  World skylane_world(f.map.graph);
  EXPECT_THROW(DrpEncoder(f.search, ActionMask::kNeighbors, true, 0, &skylane_world),
               std::invalid_argument);
}

}  // namespace
}  // namespace skylane
