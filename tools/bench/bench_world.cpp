// skylane-bench-world: in-process World::Step throughput (drone-steps/s) with random actions.
#include <benchmark/benchmark.h>

#include <vector>

#include "bench_maps.h"
#include "common/core/rng.h"
#include "common/core/task.h"
#include "common/core/world.h"

namespace skylane::bench {
namespace {

// Random walkers: a drone AT u picks uniformly among its neighbours and u itself (waiting).
// Collisions remove the drones involved (remove_drones) so that one episode keeps running; an
// episode is cut after 64 steps so the drone density stays close to the nominal count. Every
// Reset (and the task generation) is inside the timed loop. One iteration = one World::Step.
void BM_WorldStepRandom(benchmark::State& state) {
  const int nodes = static_cast<int>(state.range(0));
  const int drones = static_cast<int>(state.range(1));
  const int kind = static_cast<int>(state.range(2));
  if (drones > nodes) {
    state.SkipWithError("more drones than nodes");
    return;
  }
  auto graph = BenchGraph(nodes, kind);
  WorldConfig config;
  config.on_collision = CollisionMode::kRemoveDrones;
  config.max_steps = 64;
  World world(graph, config);
  Rng rng(42);
  uint64_t episode = 0;
  world.Reset(GenerateTask(nodes, drones, kTaskSeed, episode++));
  std::vector<NodeId> actions(drones);
  int64_t drone_steps = 0;
  for (auto _ : state) {
    if (world.done()) {
      world.Reset(GenerateTask(nodes, drones, kTaskSeed, episode++));
    }
    const auto& ds = world.drones();
    for (int i = 0; i < drones; ++i) {
      const DroneState& d = ds[i];
      if (!d.Active()) continue;
      ++drone_steps;
      if (d.pos.OnEdge()) {
        actions[i] = d.pos.next;
        continue;
      }
      const auto& nb = graph->Neighbors(d.pos.node);
      const uint64_t pick = rng.Uniform(nb.size() + 1);
      actions[i] = pick == nb.size() ? d.pos.node : nb[pick].node;
    }
    benchmark::DoNotOptimize(world.Step(actions));
  }
  state.counters["drone_steps/s"] =
      benchmark::Counter(static_cast<double>(drone_steps), benchmark::Counter::kIsRate);
  state.counters["ns/drone_step"] = benchmark::Counter(
      static_cast<double>(drone_steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["active/step"] =
      static_cast<double>(drone_steps) / static_cast<double>(state.iterations());
  state.counters["episodes"] = static_cast<double>(episode);
  state.SetLabel(KindName(kind));
}

void WorldArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"nodes", "drones", "kind"});
  for (int kind : {1, 0}) {
    for (int nodes : {43, 1000, 10000}) {
      for (int drones : {3, 30, 300}) {
        if (drones <= nodes) b->Args({nodes, drones, kind});
      }
    }
  }
}
BENCHMARK(BM_WorldStepRandom)->Apply(WorldArgs);

}  // namespace
}  // namespace skylane::bench

BENCHMARK_MAIN();
