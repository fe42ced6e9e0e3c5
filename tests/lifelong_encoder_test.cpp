// LifelongEncoder: the slots (waiting, then the legal neighbours best first), which of them are
// valid, the fleet rule's hint, a neighbour's occupancy, the order's remaining steps, a size that
// does not depend on the fleet, and the refusals.
#include "common/features/lifelong_encoder.h"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <vector>

#include "common/paths/shortest_paths.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

// 0-1 (1 step), 0-2 (2), 0-3 (3), 1-4 (1), 2-4 (3), 3-4 (1): from 0 toward 4 the neighbours rank
// 1 (1 + d(1,4) = 2), 3 (3 + 1 = 4), 2 (2 + 3 = 5): not their id order.
std::shared_ptr<const ShortestPaths> Diamond() {
  return std::make_shared<ShortestPaths>(testing_fixtures::MakeGraph(
      5, {{0, 1, 1}, {0, 2, 2}, {0, 3, 3}, {1, 4, 1}, {2, 4, 3}, {3, 4, 1}}));
}

DroneState At(NodeId node, NodeId goal, DroneStatus status = DroneStatus::kActive) {
  DroneState d;
  d.pos.node = node;
  d.start = node;
  d.goal = goal;
  d.status = status;
  return d;
}

float Entry(const SparseVector& v, int index) {
  for (int k = 0; k < v.nnz(); ++k) {
    if (static_cast<int>(v.index[k]) == index) return v.value[k];
  }
  return 0.0f;
}

TEST(LifelongEncoder, SlotsAreWaitingThenTheLegalNeighboursBestFirst) {
  auto paths = Diamond();
  LifelongEncoder enc(paths);
  ASSERT_EQ(enc.slots(), 4);  // the largest degree (3) + waiting
  std::vector<DroneState> drones = {At(0, 4)};
  Observation obs{0, 0, drones};
  const std::vector<NodeId> legal = {0, 1, 2, 3};
  const std::vector<NodeId> predicted = {1};
  SparseVector tau;
  std::vector<NodeId> slots;
  std::vector<int> valid;
  enc.Encode(obs, legal, predicted, {}, &tau, &slots, &valid);
  EXPECT_EQ(slots, (std::vector<NodeId>{0, 1, 3, 2}));
  EXPECT_EQ(valid, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(Entry(tau, enc.hint_offset() + 1), 1.0f);  // the fleet rule chose node 1: slot 1
  EXPECT_EQ(Entry(tau, enc.hint_offset() + 0), 0.0f);
  const int f = LifelongEncoder::kSlotFeatures;
  const int slot1 = enc.slots() + 1 * f, slot2 = enc.slots() + 2 * f;
  EXPECT_EQ(Entry(tau, slot1 + 2), 1.0f);               // node 1 is on a shortest path
  EXPECT_EQ(Entry(tau, slot2 + 2), 0.0f);               // node 3 is 2 steps longer
  EXPECT_FLOAT_EQ(Entry(tau, slot2 + 1), 2.0f / 3.0f);  // (3 + 1 - 2) / the longest edge
  for (int k = 0; k + 1 < tau.nnz(); ++k) EXPECT_LT(tau.index[k], tau.index[k + 1]);

  // Only the world's legal actions become valid slots (here node 2 is not legal).
  enc.Encode(obs, std::vector<NodeId>{0, 1, 3}, predicted, {}, &tau, &slots, &valid);
  EXPECT_EQ(slots, (std::vector<NodeId>{0, 1, 3, kNoNode}));
  EXPECT_EQ(valid, (std::vector<int>{0, 1, 2}));
}

TEST(LifelongEncoder, ANeighbourHeldByADroneThatStaysIsMarked) {
  auto paths = Diamond();
  LifelongEncoder enc(paths);
  std::vector<DroneState> drones = {At(0, 4), At(1, 1, DroneStatus::kArrived), At(3, 0)};
  Observation obs{0, 0, drones};
  const std::vector<NodeId> legal = {0, 1, 2, 3};
  const std::vector<NodeId> predicted = {2, 1, 0};  // drone 2 moves from 3 into 0 (me)
  SparseVector tau;
  std::vector<NodeId> slots;
  std::vector<int> valid;
  enc.Encode(obs, legal, predicted, {}, &tau, &slots, &valid);
  const int f = LifelongEncoder::kSlotFeatures;
  const int at1 = enc.slots() + 1 * f, at3 = enc.slots() + 2 * f;
  EXPECT_EQ(Entry(tau, at1 + 5), 0.0f);                // not a busy drone at 1:
  EXPECT_EQ(Entry(tau, at1 + 6), 1.0f);                // an idle one,
  EXPECT_EQ(Entry(tau, at1 + 7), 1.0f);                // which stays
  EXPECT_EQ(Entry(tau, at3 + 5), 1.0f);                // a busy drone at 3,
  EXPECT_EQ(Entry(tau, at3 + 8), 1.0f);                // coming to my node
  EXPECT_EQ(Entry(tau, enc.hint_offset() + 3), 1.0f);  // the hint: node 2 is slot 3
}

TEST(LifelongEncoder, TheSizeDoesNotGrowWithTheFleet) {
  auto paths = Diamond();
  LifelongEncoder enc(paths);
  const int size = enc.size();
  SparseVector tau;
  std::vector<NodeId> slots;
  std::vector<int> valid;
  for (int n : {1, 2, 4}) {
    std::vector<DroneState> drones;
    for (int i = 0; i < n; ++i) drones.push_back(At(i, 4));
    std::vector<NodeId> predicted(n, kNoNode);
    Observation obs{0, 0, drones};
    enc.Encode(obs, std::vector<NodeId>{0, 1, 2, 3}, predicted, {}, &tau, &slots, &valid);
    EXPECT_EQ(enc.size(), size);
    for (uint32_t i : tau.index) EXPECT_LT(static_cast<int>(i), size);
  }
}

TEST(LifelongEncoder, RemainingOrderStepsCountTheEdgeTheTargetAndTheDropOff) {
  auto paths = Diamond();
  DroneState d = At(0, 4);
  EXPECT_EQ(RemainingOrderSteps(*paths, d, {}), 2);
  EXPECT_EQ(RemainingOrderSteps(*paths, d, LifelongOrderView{2, 0}), 2 + 3);
  d.pos = Position{0, 3, 1, 3};  // on 0 -> 3 after 1 of 3 steps
  EXPECT_EQ(RemainingOrderSteps(*paths, d, {}), 2 + 1);
  d.status = DroneStatus::kArrived;
  EXPECT_EQ(RemainingOrderSteps(*paths, d, {}), 0);
}

TEST(LifelongEncoder, RefusesADroneOnAnEdgeAndAnIllegalMove) {
  auto paths = Diamond();
  LifelongEncoder enc(paths);
  SparseVector tau;
  std::vector<NodeId> slots;
  std::vector<int> valid;
  std::vector<DroneState> drones = {At(0, 4)};
  Observation obs{0, 0, drones};
  EXPECT_THROW(
      enc.Encode(obs, std::vector<NodeId>{0, 4}, std::vector<NodeId>{0}, {}, &tau, &slots, &valid),
      std::invalid_argument);  // 4 is not a neighbour of 0
  drones[0].pos = Position{0, 3, 1, 3};
  EXPECT_THROW(
      enc.Encode(obs, std::vector<NodeId>{3}, std::vector<NodeId>{3}, {}, &tau, &slots, &valid),
      std::invalid_argument);
  EXPECT_THROW(LifelongEncoder(paths, -1), std::invalid_argument);
}

}  // namespace
}  // namespace skylane
