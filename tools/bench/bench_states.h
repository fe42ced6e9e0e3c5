// Realistic DQN inputs for the benchmarks: τ from common/features/encoder.h while search drones
// fly.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/features/encoder.h"
#include "common/learn/replay_memory.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane::bench {

struct StateSet {
  std::string map;
  int nodes = 0;
  int input_size = 0;
  double mean_nnz = 0.0;
  std::vector<Transition> transitions;
};

// 3 search drones fly seeded episodes on a shipped map; every step, each active drone's
// (τ, action, reward, τ') becomes a transition, until `count` transitions are collected.
// τ is the encoder's sparse vector; valid actions use the neighbours mask.
inline StateSet CollectStates(const std::string& map_name, int count, int drones = 3) {
  const Map map = LoadMap(ResolveMapPath(map_name));
  auto paths = std::make_shared<const ShortestPaths>(map.graph);
  SearchConfig sc;
  auto search = std::make_shared<const SearchPolicy>(paths, sc);
  Encoder encoder(search, ActionMask::kNeighbors);
  WorldConfig wc;
  wc.max_steps = DefaultMaxSteps(*paths);
  World world(map.graph, wc);
  std::vector<std::unique_ptr<SearchPolicy>> policies;
  for (int i = 0; i < drones; ++i) policies.push_back(std::make_unique<SearchPolicy>(paths, sc));
  StateSet set;
  set.map = map_name;
  set.nodes = map.graph->NumNodes();
  set.input_size = encoder.size();
  int64_t nnz = 0;
  std::vector<NodeId> actions(drones);
  std::vector<SparseVector> tau(drones);
  std::vector<int> valid;
  for (uint64_t ep = 0; static_cast<int>(set.transitions.size()) < count; ++ep) {
    world.Reset(GenerateTask(set.nodes, drones, 21, ep));
    while (!world.done() && static_cast<int>(set.transitions.size()) < count) {
      std::vector<bool> was_active(drones);
      for (int i = 0; i < drones; ++i) {
        was_active[i] = world.drones()[i].Active();
        if (!was_active[i]) continue;
        encoder.Encode(Observe(world, i), &tau[i], &valid);
        actions[i] = policies[i]->Act(Observe(world, i));
      }
      const StepResult r = world.Step(actions);
      for (int i = 0; i < drones; ++i) {
        if (!was_active[i]) continue;
        Transition t;
        t.state = tau[i];
        t.action = actions[i];
        t.reward = static_cast<float>(r.team_reward);
        const bool end = world.done() || !world.drones()[i].Active();
        t.discount = end ? 0.0f : 0.9f;
        if (world.drones()[i].Active() && !world.done()) {
          encoder.Encode(Observe(world, i), &t.next, &t.next_valid);
        } else {
          t.next = tau[i];
          t.next_valid = valid;
        }
        nnz += t.state.nnz();
        set.transitions.push_back(std::move(t));
      }
    }
  }
  set.mean_nnz = static_cast<double>(nnz) / static_cast<double>(set.transitions.size());
  return set;
}

}  // namespace skylane::bench
