// ShortestPaths: Floyd–Warshall and per-goal Dijkstra agree, next hops and the episode limit.
#include "common/paths/shortest_paths.h"

#include <gtest/gtest.h>

#include "common/maps/map_generator.h"

namespace skylane {
namespace {

TEST(ShortestPaths, FloydWarshallEqualsDijkstraOnRandomMaps) {
  int checked = 0;
  for (MapKind kind : {MapKind::kNearGrid, MapKind::kRoad}) {
    for (uint64_t seed = 1; seed <= 12; ++seed) {
      GenerateOptions o;
      o.kind = kind;
      o.nodes = 5 + static_cast<int>(seed * 7 % 60);
      o.seed = seed;
      const Map m = GenerateMap(o);
      const ShortestPaths fw(m.graph, ShortestPaths::Method::kFloydWarshall);
      const ShortestPaths dj(m.graph, ShortestPaths::Method::kDijkstra);
      ASSERT_EQ(fw.method(), ShortestPaths::Method::kFloydWarshall);
      ASSERT_EQ(dj.method(), ShortestPaths::Method::kDijkstra);
      const int n = m.graph->NumNodes();
      for (NodeId u = 0; u < n; ++u) {
        for (NodeId v = 0; v < n; ++v) {
          ASSERT_EQ(fw.Distance(u, v), dj.Distance(u, v))
              << "seed " << seed << " " << u << "->" << v;
          ASSERT_EQ(fw.NextHop(u, v), dj.NextHop(u, v));
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(ShortestPaths, NextHopIsTheLowestIdNeighbourOnAShortestPath) {
  GenerateOptions o;
  o.nodes = 30;
  o.seed = 7;
  const Map m = GenerateMap(o);
  const ShortestPaths sp(m.graph);
  const Graph& g = *m.graph;
  for (NodeId u = 0; u < g.NumNodes(); ++u) {
    for (NodeId t = 0; t < g.NumNodes(); ++t) {
      const NodeId h = sp.NextHop(u, t);
      if (u == t) {
        EXPECT_EQ(h, kNoNode);
        continue;
      }
      ASSERT_NE(h, kNoNode);
      EXPECT_EQ(g.Steps(u, h) + sp.Distance(h, t), sp.Distance(u, t));
      for (const Neighbor& nb : g.Neighbors(u)) {
        if (nb.node >= h) break;
        EXPECT_NE(nb.steps + sp.Distance(nb.node, t), sp.Distance(u, t)) << "lower id on a path";
      }
    }
  }
}

TEST(ShortestPaths, HandMadeStepsAndSymmetry) {
  // 0 -(3 steps)- 1 -(1)- 2, and 0 -(1)- 3 -(1)- 2: the short way is 0-3-2.
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode({});
  g->AddEdge(0, 1, 3.0);
  g->AddEdge(1, 2, 1.0);
  g->AddEdge(0, 3, 1.0);
  g->AddEdge(3, 2, 1.0);
  for (auto method : {ShortestPaths::Method::kFloydWarshall, ShortestPaths::Method::kDijkstra}) {
    const ShortestPaths sp(g, method);
    EXPECT_EQ(sp.Distance(0, 2), 2);
    EXPECT_EQ(sp.Distance(2, 0), 2);
    EXPECT_EQ(sp.Distance(0, 1), 3);
    EXPECT_EQ(sp.Distance(1, 1), 0);
    EXPECT_EQ(sp.NextHop(0, 2), 3);
    EXPECT_EQ(sp.NextHop(0, 1), 1);  // direct 3 steps ties 0-3-2-1 (3 steps): lowest id wins
  }
}

TEST(ShortestPaths, UnreachableWhenDisconnected) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode({});
  g->AddEdge(0, 1, 1.0);
  g->AddEdge(2, 3, 1.0);
  for (auto method : {ShortestPaths::Method::kFloydWarshall, ShortestPaths::Method::kDijkstra}) {
    const ShortestPaths sp(g, method);
    EXPECT_EQ(sp.Distance(0, 3), kUnreachable);
    EXPECT_EQ(sp.NextHop(0, 3), kNoNode);
    EXPECT_EQ(sp.Distance(2, 3), 1);
  }
  EXPECT_THROW(ShortestPaths(g).Distance(0, 9), std::out_of_range);
}

TEST(ShortestPaths, AutoPicksFloydWarshallForSmallMapsOnly) {
  GenerateOptions small;
  small.nodes = 20;
  EXPECT_EQ(ShortestPaths(GenerateMap(small).graph).method(),
            ShortestPaths::Method::kFloydWarshall);
  GenerateOptions big;
  big.nodes = kFloydWarshallMaxNodes + 50;
  const Map m = GenerateMap(big);
  const ShortestPaths sp(m.graph);
  EXPECT_EQ(sp.method(), ShortestPaths::Method::kDijkstra);
  const std::vector<int> ref = DijkstraSteps(*m.graph, 5);
  for (NodeId v = 0; v < m.graph->NumNodes(); ++v) EXPECT_EQ(sp.Distance(v, 5), ref[v]);
}

TEST(ShortestPaths, DefaultMaxStepsIsGenerous) {
  GenerateOptions o;
  o.nodes = 40;
  o.kind = MapKind::kRoad;
  const Map m = GenerateMap(o);
  const ShortestPaths sp(m.graph);
  int diameter = 0;
  for (NodeId u = 0; u < m.graph->NumNodes(); ++u) {
    for (NodeId v = 0; v < m.graph->NumNodes(); ++v)
      diameter = std::max(diameter, sp.Distance(u, v));
  }
  EXPECT_GE(DefaultMaxSteps(sp), 4 * diameter);
  EXPECT_GE(DefaultMaxSteps(sp), 100);
}

TEST(ShortestPaths, DefaultMaxStepsIsAtMostTheEpisodeLimit) {
  // A chain of 300 edges of 100,000 steps: 4 x its diameter would be a 1.2e8-step episode;
  // DefaultMaxSteps stops at kMaxEpisodeSteps.
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i <= 300; ++i) g->AddNode({});
  for (int i = 0; i < 300; ++i) g->AddEdge(i, i + 1, kMaxEdgeSteps);
  const ShortestPaths sp(g);
  EXPECT_EQ(sp.Distance(0, 300), 300 * kMaxEdgeSteps);
  EXPECT_EQ(DefaultMaxSteps(sp), kMaxEpisodeSteps);
}

}  // namespace
}  // namespace skylane
