// The planner under DRP rules: exact flights, the challenge's lower bound, collision-free plans.
#include "common/drp/drp_planner.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "common/drp/drp_episode.h"
#include "common/drp/drp_map.h"

namespace skylane {
namespace {

const std::string kMaps = std::string(SKYLANE_SOURCE_DIR) + "/maps/drp";

TEST(DrpFlights, AreThePointsTheRulesFly) {
  const Map m = LoadDrpMapNamed(kMaps, "map_aoba01");
  const DrpFlights flights(m.graph, 5.0);
  DrpEpisode e(m.graph, DrpConfig{});
  int checked = 0;
  for (NodeId u = 0; u < m.graph->NumNodes(); ++u) {
    for (const Neighbor& nb : m.graph->Neighbors(u)) {
      const auto& flight = flights.Flight(u, nb.node);
      e.Reset({u}, {nb.node});
      for (const DrpPoint& p : flight) {
        ASSERT_FALSE(e.done());
        e.Step(&nb.node);
        ASSERT_EQ(e.drones()[0].x, p.x);
        ASSERT_EQ(e.drones()[0].y, p.y);
      }
      EXPECT_EQ(e.drones()[0].at, nb.node);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2 * m.graph->NumEdges());
}

TEST(DrpPlanner, TheChallengesLowerBoundIs7304) {
  std::ifstream in(kMaps + "/problems.json");
  const auto j = nlohmann::json::parse(in);
  int sum = 0;
  for (const auto& p : j["instances"]) {
    const Map m = LoadDrpMapNamed(kMaps, p["map"].get<std::string>());
    const DrpFlights flights(m.graph, 5.0);
    sum += DrpLowerBound(flights, p["start"].get<std::vector<NodeId>>(),
                         p["goal"].get<std::vector<NodeId>>());
  }
  EXPECT_EQ(sum, 7304);
}

TEST(DrpPlanner, PlansRunCollisionFreeThroughTheRules) {
  std::ifstream in(kMaps + "/problems.json");
  const auto j = nlohmann::json::parse(in);
  const Map m = LoadDrpMapNamed(kMaps, "map_3x3");
  const DrpFlights flights(m.graph, 5.0);
  int problems = 0;
  for (const auto& p : j["instances"]) {
    if (p["map"] != "map_3x3") continue;
    const auto starts = p["start"].get<std::vector<NodeId>>();
    const auto goals = p["goal"].get<std::vector<NodeId>>();
    const DrpPlan plan = PlanPrioritized(flights, starts, goals);
    ASSERT_TRUE(plan.complete) << "problem " << p["id"];
    EXPECT_GE(plan.cost, DrpLowerBound(flights, starts, goals));
    DrpEpisode e(m.graph, DrpConfig{});
    e.Reset(starts, goals);
    for (const auto& actions : plan.actions) {
      ASSERT_FALSE(e.done());
      e.Step(actions.data());
      ASSERT_FALSE(e.collided()) << "problem " << p["id"] << " step " << e.step();
    }
    EXPECT_TRUE(e.done());
    EXPECT_TRUE(e.AllReached());
    for (size_t i = 0; i < starts.size(); ++i) {
      EXPECT_EQ(e.drones()[i].arrival_step, plan.arrival[i]);
    }
    ++problems;
  }
  EXPECT_EQ(problems, 10);
}

}  // namespace
}  // namespace skylane
