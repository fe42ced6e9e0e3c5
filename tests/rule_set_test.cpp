// The rule-set seam: World is a facade over skylane's or DRP's rules, built by name through
// MakeWorld; DRP state is reached through common/drp, never through World; copies are deep.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/core/rules.h"
#include "common/core/skylane_rules.h"
#include "common/core/world.h"
#include "common/drp/drp_rules.h"
#include "common/drp/world_factory.h"
#include "drp_line.h"

namespace skylane {
namespace {

WorldConfig Drp() {
  WorldConfig c;
  c.rules = RuleSetKind::kDrp;
  return c;
}

TEST(WorldDrpRules, TheWorldRunsTheDrpRulesWhenChosen) {
  World w = MakeWorld(Line({{0, 0}, {12, 0}}), Drp());
  ASSERT_NE(DrpEpisodeOf(w), nullptr);
  EXPECT_EQ(w.rule_set().kind(), RuleSetKind::kDrp);
  w.Reset(Task{{0}, {1}});
  std::vector<NodeId> legal;
  LegalActions(w, 0, &legal);
  EXPECT_EQ(legal, (std::vector<NodeId>{0, 1}));
  StepResult r = w.Step({1});
  EXPECT_EQ(r.rewards, std::vector<double>{-5.0});
  EXPECT_TRUE(w.drones()[0].pos.OnEdge());
  EXPECT_EQ(w.drones()[0].pos.next, 1);
  w.Step({1});
  r = w.Step({1});
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.drones()[0].status, DroneStatus::kArrived);
  EXPECT_EQ(w.team_cost(), 3);  // the arrival step
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].type, EventType::kArrived);
  EXPECT_EQ(ParseRuleSet("drp"), RuleSetKind::kDrp);
  EXPECT_THROW(ParseRuleSet("dr"), std::invalid_argument);
  World skylane_world(Line({{0, 0}, {12, 0}}));
  EXPECT_EQ(DrpEpisodeOf(skylane_world), nullptr);  // the default stays skylane's rules
  EXPECT_EQ(skylane_world.rule_set().kind(), RuleSetKind::kSkylane);
}

TEST(WorldDrpRules, TheWorldsTimeLimitIsItsMaxSteps) {
  WorldConfig c = Drp();
  c.max_steps = 7;
  DrpConfig drp;
  drp.time_limit = 50;  // replaced by max_steps
  World w = MakeWorld(Line({{0, 0}, {100, 0}}), c, drp);
  EXPECT_EQ(DrpEpisodeOf(w)->config().time_limit, 7);
  w.Reset(Task{{0}, {1}});
  int steps = 0;
  while (!w.done()) {
    w.Step({1});
    ++steps;
  }
  EXPECT_EQ(steps, 7);
  EXPECT_TRUE(w.truncated());
}

TEST(RuleSetSeam, AWorldUnderDrpRulesIsBuiltByMakeWorldOnly) {
  try {
    World w(Line({{0, 0}, {12, 0}}), Drp());
    FAIL() << "World(graph, drp config) built a world";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("MakeWorld"), std::string::npos) << e.what();
  }
  // A rule set of another kind than the configuration names is refused.
  EXPECT_THROW(World(Line({{0, 0}, {12, 0}}), WorldConfig{},
                     std::make_unique<DrpRules>(Line({{0, 0}, {12, 0}}), Drp(), DrpConfig{})),
               std::invalid_argument);
  EXPECT_THROW(SkylaneRules(Line({{0, 0}, {12, 0}}), Drp()), std::invalid_argument);
  WorldConfig bad = Drp();
  bad.max_steps = 0;
  try {
    MakeWorld(Line({{0, 0}, {12, 0}}), bad);
    FAIL() << "max_steps 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_steps"), std::string::npos) << e.what();
  }
}

TEST(RuleSetSeam, AMidEpisodeResetIsRefusedUnderDrpRules) {
  World w = MakeWorld(Line({{0, 0}, {12, 0}}), Drp());
  w.Reset(Task{{0}, {1}});
  const std::vector<DroneState> drones = w.drones();
  EXPECT_THROW(w.Reset(drones, 1), std::logic_error);
  World s(Line({{0, 0}, {12, 0}}));
  s.Reset(Task{{0}, {1}});
  s.Reset(s.drones(), 5);  // skylane's rules describe their whole state in DroneState
  EXPECT_EQ(s.step(), 5);
  EXPECT_FALSE(s.done());
}

// A copied world owns a copy of its rule set's state: stepping one leaves the other alone.
TEST(RuleSetSeam, CopiesAreDeepUnderEveryRuleSet) {
  for (const WorldConfig& c : {WorldConfig{}, Drp()}) {
    World a = MakeWorld(Line({{0, 0}, {12, 0}, {24, 0}}), c);
    a.Reset(Task{{0}, {2}});
    World b = a;
    b.Step({1});
    EXPECT_EQ(a.step(), 0) << ToString(c.rules);
    EXPECT_EQ(b.step(), 1) << ToString(c.rules);
    EXPECT_EQ(a.drones()[0].pos.node, 0) << ToString(c.rules);
    if (c.rules == RuleSetKind::kDrp) {
      EXPECT_DOUBLE_EQ(DrpEpisodeOf(a)->drones()[0].x, 0.0);
      EXPECT_GT(DrpEpisodeOf(b)->drones()[0].x, 0.0);
    }
    World d = MakeWorld(Line({{0, 0}, {12, 0}}), WorldConfig{});
    d = b;  // assignment clones too
    EXPECT_EQ(d.rule_set().kind(), c.rules);
    d.Step({1});
    EXPECT_EQ(b.step(), 1);
    EXPECT_EQ(d.step(), 2);
  }
}

TEST(RuleSetSeam, SkylaneOnlyToolsRefuseOtherRuleSetsByName) {
  EXPECT_NO_THROW(RequireSkylaneRules(RuleSetKind::kSkylane, "--compare-optimal"));
  try {
    RequireSkylaneRules(RuleSetKind::kDrp, "--compare-optimal");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--compare-optimal handles skylane rules only, not drp rules");
  }
}

}  // namespace
}  // namespace skylane
