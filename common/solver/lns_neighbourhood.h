// Large-neighbourhood choices of the fleet planner: which drones one repair replans, chosen
// adaptively among blocking, junction and random neighbourhoods.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "common/core/rng.h"
#include "common/core/task.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

// Where each drone of a plan is AT a node, and when: one entry per run AT a node (times lo..hi).
// Kept up to date drone by drone as repairs replace paths.
class VisitIndex {
 public:
  struct Visit {
    int drone = 0;
    int lo = 0;
    int hi = 0;
  };

  VisitIndex(int num_nodes, int num_drones);
  // Replaces the visits of `drone` by those of `path`.
  void Set(int drone, const TimedPath& path);
  const std::vector<Visit>& At(NodeId v) const { return at_[v]; }

 private:
  std::vector<std::vector<Visit>> at_;         // per node
  std::vector<std::vector<NodeId>> nodes_of_;  // per drone: the nodes it has visits at
};

enum class NeighbourhoodKind : uint8_t {
  // a delayed drone and the drones AT the nodes of one of its shortest paths around the times it
  // would be there (the drones that block it), then drones met on its current path
  kBlocking,
  // the drones AT a node where a delayed drone waits, closest in time first, then at the
  // neighbouring nodes
  kJunction,
  kRandom,  // drones drawn uniformly
};
constexpr int kNumNeighbourhoodKinds = 3;
const char* ToString(NeighbourhoodKind k);

// Chooses the neighbourhood of each repair. Adaptive (large-neighbourhood search): the kind and
// the size (size, 2 size or 4 size drones) are drawn by roulette over weights that follow the
// cost a repair removed per unit of work (kWorkUnit SIPP expansions); every
// enabled kind and every size keeps at least kMinKindShare of the draws. Not adaptive: kinds
// uniformly, always `size` drones. Without a delayed drone the neighbourhood is random.
class NeighbourhoodSelector {
 public:
  static constexpr double kReaction = 0.1;  // weight <- (1-r) weight + r * gain per work unit
  static constexpr double kWorkUnit = 1000.0;
  static constexpr double kMinKindShare = 0.05;  // probability floor of each kind and size
  static constexpr int kNumSizes = 3;            // size, 2 size, 4 size

  // `kinds`: bit k set when NeighbourhoodKind k may be drawn (0 = all).
  NeighbourhoodSelector(const ShortestPaths& paths, const Task& task, int size, bool adaptive,
                        uint32_t kinds = 0);

  // Fills `hood` with the drawn number of distinct drones (at most all); `plan` is the current
  // plan, `delay` its delay per drone (arrival minus shortest path), `visits` its visit index.
  NeighbourhoodKind Choose(const std::vector<TimedPath>& plan, const std::vector<int>& delay,
                           const VisitIndex& visits, Rng& rng, std::vector<int>* hood);
  // The last repair, of kind `k`, lowered the team cost by `gain` (0 when rejected) for `work`
  // SIPP expansions.
  void Reward(NeighbourhoodKind k, int gain, int64_t work);
  const std::array<double, kNumNeighbourhoodKinds>& weights() const { return weights_; }
  const std::array<double, kNumSizes>& size_weights() const { return size_weights_; }

 private:
  int PickDelayed(const std::vector<int>& delay, Rng& rng) const;  // by delay; -1 when none
  void Blocking(int a, const std::vector<TimedPath>& plan, const VisitIndex& visits, Rng& rng);
  void Junction(int a, const std::vector<TimedPath>& plan, const VisitIndex& visits, Rng& rng);
  bool Add(int d);  // false when full or already in
  bool Full() const { return static_cast<int>(hood_->size()) >= size_; }

  const ShortestPaths& paths_;
  const Task& task_;
  int size_;  // of the neighbourhood being chosen
  std::array<int, kNumSizes> sizes_;
  int size_arm_ = 0;  // the size of the last choice
  bool adaptive_;
  uint32_t kinds_;
  std::array<double, kNumNeighbourhoodKinds> weights_;
  std::array<double, kNumSizes> size_weights_;
  std::vector<char> chosen_;
  std::vector<int>* hood_ = nullptr;
  std::vector<int> scratch_;
};

}  // namespace skylane
