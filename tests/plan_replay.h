// For planner tests: replays planned paths in a World (one PlanPolicy per drone) and expects them
// to arrive with no collision at the planned cost. A test that includes this header also includes
// common/policy/episode_runner.h and plan_policy.h itself, so that it links skylane_policy.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "common/core/world.h"
#include "common/paths/path_checker.h"
#include "common/policy/episode_runner.h"
#include "common/policy/plan_policy.h"

namespace skylane::testing_fixtures {

inline void ExpectReplays(const std::shared_ptr<const Graph>& graph, const Task& task,
                          const std::vector<TimedPath>& paths, bool vanish, int max_steps) {
  WorldConfig wc;
  wc.vanish_at_goal = vanish;
  wc.max_steps = max_steps;
  World world(graph, wc);
  std::vector<PlanPolicy> drones(task.NumDrones());
  std::vector<Policy*> ps;
  for (int i = 0; i < task.NumDrones(); ++i) {
    drones[i].SetPath(paths[i]);
    ps.push_back(&drones[i]);
  }
  const EpisodeStats stats = RunEpisode(world, task, ps);
  EXPECT_EQ(stats.collisions, 0);
  EXPECT_TRUE(stats.AllArrived());
  EXPECT_EQ(stats.team_cost, PathsCost(paths));
}

}  // namespace skylane::testing_fixtures
