// Stepping speed of the C++ DRP rules with random available actions.
#pragma once

#include <cstdint>
#include <string>

namespace skylane::drp {

struct BenchOptions {
  std::string maps_dir;
  std::string map = "map_3x3";
  int drones = 3;
  int64_t steps = 10'000'000;
  uint64_t seed = 1;
  bool through_world = false;  // World::Step (StepResult per step) instead of DrpEpisode::Step
};

struct BenchResult {
  int64_t steps = 0;
  int64_t episodes = 0;
  double seconds = 0;           // wall clock
  double cpu_seconds = 0;       // CPU time of this process (the machine may be shared)
  double steps_per_second = 0;  // per CPU second
};

// Every drone picks uniformly among its available actions (wait included) each step; a new
// seeded task starts whenever an episode ends (collision, all at goal, 100 steps), inside the
// timed loop.
BenchResult RunBench(const BenchOptions& options);

}  // namespace skylane::drp
