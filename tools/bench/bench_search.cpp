// skylane-bench-search: world stepping with search drones (common/policy/search_policy.h) and the
// cost of one search decision per drone, on generated road maps.
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>
#include <memory>
#include <vector>

#include "bench_maps.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane::bench {
namespace {

constexpr int kRoad = 1;

std::shared_ptr<const ShortestPaths> BenchPaths(int nodes) {
  static std::map<int, std::shared_ptr<const ShortestPaths>> cache;
  auto& slot = cache[nodes];
  if (!slot) slot = std::make_shared<const ShortestPaths>(BenchGraph(nodes, kRoad));
  return slot;
}

// The shared set-up of both benchmarks, from the arguments (nodes, drones, rule): the road map's
// shortest paths, a world that removes colliding pairs with the map's default step limit, and
// the search rule.
struct SearchSetup {
  explicit SearchSetup(const benchmark::State& state)
      : paths(BenchPaths(static_cast<int>(state.range(0)))) {
    world.on_collision = CollisionMode::kRemoveDrones;
    world.max_steps = DefaultMaxSteps(*paths);
    search.rule = state.range(2) == 0 ? SearchRule::kPaper : SearchRule::kImproved;
  }
  std::shared_ptr<const ShortestPaths> paths;
  WorldConfig world;
  SearchConfig search;
};

// Asks for the distance rows of a task's goals (lazy Dijkstra on large maps) outside the timed
// region; returns the milliseconds it took.
double WarmGoals(const ShortestPaths& paths, const Task& task) {
  const auto t0 = std::chrono::steady_clock::now();
  for (NodeId g : task.goals) benchmark::DoNotOptimize(paths.DistancesTo(g).data());
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// D search drones, one SearchPolicy each (sharing one ShortestPaths: kAuto = Floyd–Warshall up
// to 256 nodes, lazy Dijkstra above). One iteration = D decisions + one World::Step. Episodes
// end as the world says (all arrived, a collision with remove_drones removes the pair, or
// DefaultMaxSteps); then the next task. Distance rows for new goals are computed with the
// timer paused and reported as dijkstra_ms/episode.
void BM_SearchStep(benchmark::State& state) {
  const int nodes = static_cast<int>(state.range(0));
  const int drones = static_cast<int>(state.range(1));
  const SearchSetup setup(state);
  const SearchRule rule = setup.search.rule;
  const auto& paths = setup.paths;
  const SearchConfig& sc = setup.search;
  World world(paths->graph_ptr(), setup.world);
  std::vector<std::unique_ptr<SearchPolicy>> policies;
  for (int i = 0; i < drones; ++i) policies.push_back(std::make_unique<SearchPolicy>(paths, sc));
  uint64_t episode = 0;
  double dijkstra_ms = 0;
  auto next_task = [&] {
    const Task t = GenerateTask(nodes, drones, kTaskSeed, episode++);
    dijkstra_ms += WarmGoals(*paths, t);
    world.Reset(t);
  };
  next_task();
  std::vector<NodeId> actions(drones);
  int64_t drone_steps = 0, arrived = 0, crashed_pairs = 0, truncated = 0, finished = 0;
  for (auto _ : state) {
    if (world.done()) {
      state.PauseTiming();
      arrived += world.arrived();
      crashed_pairs += world.total_collisions();
      truncated += world.truncated() ? 1 : 0;
      ++finished;
      next_task();
      state.ResumeTiming();
    }
    for (int i = 0; i < drones; ++i) {
      if (!world.drones()[i].Active()) continue;
      ++drone_steps;
      actions[i] = policies[i]->Act(Observe(world, i));
    }
    benchmark::DoNotOptimize(world.Step(actions));
  }
  state.counters["drone_steps/s"] =
      benchmark::Counter(static_cast<double>(drone_steps), benchmark::Counter::kIsRate);
  state.counters["us/drone_step"] =
      benchmark::Counter(static_cast<double>(drone_steps) * 1e-6,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["active/step"] =
      static_cast<double>(drone_steps) / static_cast<double>(state.iterations());
  state.counters["episodes_done"] = static_cast<double>(finished);
  if (finished > 0) {
    state.counters["goal_rate"] = static_cast<double>(arrived) / (finished * drones);
    state.counters["collisions/ep"] = static_cast<double>(crashed_pairs) / finished;
    state.counters["truncated/ep"] = static_cast<double>(truncated) / finished;
  }
  state.counters["dijkstra_ms/ep"] = dijkstra_ms / static_cast<double>(episode);
  state.SetLabel(std::string(ToString(rule)) +
                 (paths->method() == ShortestPaths::Method::kFloydWarshall ? " fw" : " dijkstra"));
}

// One search decision (Act) of one drone standing AT a node (drones on an edge have nothing to
// decide). The observations are snapshots taken while search drones fly episodes (from the
// start), so they hold the realistic mix of drones at nodes and on edges; up to 64 drones per
// snapshot, 256 (snapshot, drone) pairs in all, cycled.
void BM_SearchDecision(benchmark::State& state) {
  const int nodes = static_cast<int>(state.range(0));
  const int drones = static_cast<int>(state.range(1));
  const SearchSetup setup(state);
  const SearchRule rule = setup.search.rule;
  const auto& paths = setup.paths;
  const SearchConfig& sc = setup.search;
  World world(paths->graph_ptr(), setup.world);
  SearchPolicy policy(paths, sc);
  struct Sample {
    std::vector<DroneState> drones;
    int step;
    DroneId self;
  };
  std::vector<Sample> samples;
  std::vector<NodeId> actions(drones);
  constexpr size_t kSamples = 256;
  for (uint64_t ep = 0; samples.size() < kSamples && ep < 64; ++ep) {
    const Task task = GenerateTask(nodes, drones, kTaskSeed, ep);
    WarmGoals(*paths, task);
    world.Reset(task);
    for (int t = 0; !world.done() && samples.size() < kSamples; ++t) {
      // Every step, up to 64 drones at nodes (so 300 drones need only a few costly steps).
      int taken = 0;
      for (int i = 0; i < drones && taken < 64 && samples.size() < kSamples; ++i) {
        const DroneState& d = world.drones()[i];
        if (d.Active() && !d.pos.OnEdge()) {
          samples.push_back({world.drones(), world.step(), i});
          ++taken;
        }
      }
      for (int i = 0; i < drones; ++i) actions[i] = policy.Act(Observe(world, i));
      world.Step(actions);
    }
  }
  if (samples.empty()) {
    state.SkipWithError("no drone at a node to decide");
    return;
  }
  size_t k = 0;
  for (auto _ : state) {
    const Sample& s = samples[k];
    benchmark::DoNotOptimize(
        policy.Act(Observation{s.self, s.step, std::span<const DroneState>(s.drones)}));
    if (++k == samples.size()) k = 0;
  }
  state.counters["samples"] = static_cast<double>(samples.size());
  state.SetLabel(ToString(rule));
}

void SearchArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"nodes", "drones", "rule"});
  for (int rule : {1, 0}) {
    for (int nodes : {43, 1000, 10000}) {
      for (int drones : {3, 30, 300}) {
        if (drones <= nodes) b->Args({nodes, drones, rule});
      }
    }
  }
}
BENCHMARK(BM_SearchStep)->Apply(SearchArgs);
BENCHMARK(BM_SearchDecision)->Apply(SearchArgs);

}  // namespace
}  // namespace skylane::bench

BENCHMARK_MAIN();
