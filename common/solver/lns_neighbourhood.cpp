#include "common/solver/lns_neighbourhood.h"

#include <algorithm>
#include <cstdlib>
#include <numeric>

namespace skylane {
namespace {

constexpr double kMinWeight = 1e-6;    // no weight decays to zero (the roulette stays defined)
constexpr int kJunctionMaxNodes = 64;  // a junction neighbourhood looks this far around its node

template <typename T>
void Shuffle(std::vector<T>& v, Rng& rng) {
  for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) {
    std::swap(v[i], v[rng.Uniform(static_cast<uint64_t>(i) + 1)]);
  }
}

// Distance in time between the run lo..hi and the time t (0 when t is inside it).
int TimeGap(const VisitIndex::Visit& v, int t) {
  if (t < v.lo) return v.lo - t;
  if (t > v.hi) return t - v.hi;
  return 0;
}

}  // namespace

VisitIndex::VisitIndex(int num_nodes, int num_drones) : at_(num_nodes), nodes_of_(num_drones) {}

void VisitIndex::Set(int drone, const TimedPath& path) {
  for (NodeId v : nodes_of_[drone]) {
    auto& list = at_[v];
    for (size_t i = 0; i < list.size();) {
      if (list[i].drone == drone) {
        list[i] = list.back();
        list.pop_back();
      } else {
        ++i;
      }
    }
  }
  nodes_of_[drone].clear();
  const auto& s = path.states;
  for (int t = 0; t < static_cast<int>(s.size()); ++t) {
    if (s[t].OnEdge()) continue;
    int end = t;
    while (end + 1 < static_cast<int>(s.size()) && !s[end + 1].OnEdge() &&
           s[end + 1].node == s[t].node) {
      ++end;
    }
    at_[s[t].node].push_back(Visit{drone, t, end});
    nodes_of_[drone].push_back(s[t].node);
    t = end;
  }
}

const char* ToString(NeighbourhoodKind k) {
  switch (k) {
    case NeighbourhoodKind::kBlocking:
      return "blocking";
    case NeighbourhoodKind::kJunction:
      return "junction";
    case NeighbourhoodKind::kRandom:
      return "random";
  }
  return "?";
}

NeighbourhoodSelector::NeighbourhoodSelector(const ShortestPaths& paths, const Task& task, int size,
                                             bool adaptive, uint32_t kinds)
    : paths_(paths),
      task_(task),
      size_(std::min(task.NumDrones(), std::max(1, size))),
      adaptive_(adaptive),
      kinds_(kinds == 0 ? (1u << kNumNeighbourhoodKinds) - 1 : kinds),
      chosen_(task.NumDrones(), 0) {
  for (int i = 0; i < kNumSizes; ++i) sizes_[i] = std::min(task.NumDrones(), size_ << i);
  weights_.fill(1.0);
  size_weights_.fill(1.0);
}

namespace {

// Roulette over `weights` (each at least kMinKindShare of their sum; 0 where not enabled).
template <size_t N>
int Roulette(const std::array<double, N>& weights, const std::array<bool, N>& enabled,
             double min_share, Rng& rng) {
  double sum = 0.0;
  for (size_t k = 0; k < N; ++k) sum += enabled[k] ? weights[k] : 0.0;
  std::array<double, N> p{};
  double total = 0.0;
  int last = 0;
  for (size_t k = 0; k < N; ++k) {
    p[k] = enabled[k] ? std::max(weights[k], min_share * sum) : 0.0;
    total += p[k];
    if (enabled[k]) last = static_cast<int>(k);
  }
  double r = rng.UniformReal() * total;
  for (size_t k = 0; k < N; ++k) {
    if (p[k] > 0.0 && r < p[k]) return static_cast<int>(k);
    r -= p[k];
  }
  return last;
}

}  // namespace

bool NeighbourhoodSelector::Add(int d) {
  if (Full() || chosen_[d]) return false;
  chosen_[d] = 1;
  hood_->push_back(d);
  return true;
}

int NeighbourhoodSelector::PickDelayed(const std::vector<int>& delay, Rng& rng) const {
  const long long total = std::accumulate(delay.begin(), delay.end(), 0LL);
  if (total <= 0) return -1;
  long long r = static_cast<long long>(rng.Uniform(static_cast<uint64_t>(total)));
  for (int d = 0; d < static_cast<int>(delay.size()); ++d) {
    r -= delay[d];
    if (r < 0) return d;
  }
  return -1;
}

void NeighbourhoodSelector::Blocking(int a, const std::vector<TimedPath>& plan,
                                     const VisitIndex& visits, Rng& rng) {
  // Walk one shortest path of `a` (ties broken at random) at the times it would fly it alone;
  // a drone AT one of its nodes within [ideal time - incoming edge, ideal time + delay + outgoing
  // edge] stands in its way (on the node or head-on on an adjacent edge).
  const Graph& graph = paths_.graph();
  const NodeId goal = task_.goals[a];
  const std::span<const int> h = paths_.DistancesTo(goal);
  NodeId u = task_.starts[a];
  const int delay = static_cast<int>(plan[a].states.size()) - 1 - h[u];
  int tau = 0, k_in = 0;
  scratch_.clear();
  while (true) {
    NodeId next = kNoNode;
    int k_out = 0, ties = 0;
    if (u != goal) {
      for (const Neighbor& nb : graph.Neighbors(u)) {
        if (h[nb.node] + nb.steps != h[u]) continue;
        if (rng.Uniform(static_cast<uint64_t>(++ties)) == 0) {
          next = nb.node;
          k_out = nb.steps;
        }
      }
    }
    const int lo = tau - k_in, hi = tau + delay + k_out;
    for (const VisitIndex::Visit& v : visits.At(u)) {
      if (v.drone != a && v.hi >= lo && v.lo <= hi) scratch_.push_back(v.drone);
    }
    if (next == kNoNode) break;
    tau += k_out;
    k_in = k_out;
    u = next;
  }
  std::sort(scratch_.begin(), scratch_.end());
  scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
  Shuffle(scratch_, rng);
  for (int d : scratch_) Add(d);
  if (Full()) return;
  // then drones met anywhere on its current path
  scratch_.clear();
  for (const Position& p : plan[a].states) {
    if (p.OnEdge()) continue;
    for (const VisitIndex::Visit& v : visits.At(p.node)) {
      if (!chosen_[v.drone]) scratch_.push_back(v.drone);
    }
  }
  std::sort(scratch_.begin(), scratch_.end());
  scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
  Shuffle(scratch_, rng);
  for (int d : scratch_) Add(d);
}

void NeighbourhoodSelector::Junction(int a, const std::vector<TimedPath>& plan,
                                     const VisitIndex& visits, Rng& rng) {
  // A node where `a` waits (else any node of its path), and when.
  const auto& s = plan[a].states;
  scratch_.clear();
  for (int t = 0; t + 1 < static_cast<int>(s.size()); ++t) {
    if (!s[t].OnEdge() && !s[t + 1].OnEdge() && s[t].node == s[t + 1].node) scratch_.push_back(t);
  }
  if (scratch_.empty()) {
    for (int t = 0; t < static_cast<int>(s.size()); ++t) {
      if (!s[t].OnEdge()) scratch_.push_back(t);
    }
  }
  const int t0 = scratch_[rng.Uniform(scratch_.size())];
  const NodeId center = s[t0].node;
  // Breadth-first from it; at each node the drones closest in time to t0 first.
  const Graph& graph = paths_.graph();
  std::vector<NodeId> frontier{center};
  std::vector<NodeId> seen{center};
  std::vector<std::pair<int, int>> by_gap;  // (time gap, drone)
  for (size_t i = 0; i < frontier.size() && !Full(); ++i) {
    const NodeId u = frontier[i];
    by_gap.clear();
    for (const VisitIndex::Visit& v : visits.At(u)) {
      if (!chosen_[v.drone]) by_gap.push_back({TimeGap(v, t0), v.drone});
    }
    std::sort(by_gap.begin(), by_gap.end());
    for (const auto& [gap, d] : by_gap) Add(d);
    if (static_cast<int>(frontier.size()) >= kJunctionMaxNodes) continue;
    for (const Neighbor& nb : graph.Neighbors(u)) {
      if (std::find(seen.begin(), seen.end(), nb.node) != seen.end()) continue;
      seen.push_back(nb.node);
      frontier.push_back(nb.node);
    }
  }
}

NeighbourhoodKind NeighbourhoodSelector::Choose(const std::vector<TimedPath>& plan,
                                                const std::vector<int>& delay,
                                                const VisitIndex& visits, Rng& rng,
                                                std::vector<int>* hood) {
  hood_ = hood;
  hood->clear();
  std::array<bool, kNumNeighbourhoodKinds> kinds{};
  for (int k = 0; k < kNumNeighbourhoodKinds; ++k) kinds[k] = (kinds_ >> k) & 1u;
  const int kind = Roulette(weights_, kinds, kMinKindShare, rng);
  std::array<bool, kNumSizes> sizes{};
  sizes[0] = true;
  for (int i = 1; i < kNumSizes; ++i) sizes[i] = adaptive_ && sizes_[i] > sizes_[i - 1];
  size_arm_ = Roulette(size_weights_, sizes, kMinKindShare, rng);
  size_ = sizes_[size_arm_];
  auto chosen_kind = static_cast<NeighbourhoodKind>(kind);
  const int a = chosen_kind == NeighbourhoodKind::kRandom ? -1 : PickDelayed(delay, rng);
  if (a < 0) {
    chosen_kind = NeighbourhoodKind::kRandom;
  } else {
    Add(a);
    if (chosen_kind == NeighbourhoodKind::kBlocking) {
      Blocking(a, plan, visits, rng);
    } else {
      Junction(a, plan, visits, rng);
    }
  }
  const int n = task_.NumDrones();
  while (!Full()) Add(static_cast<int>(rng.Uniform(static_cast<uint64_t>(n))));
  for (int d : *hood) chosen_[d] = 0;
  hood_ = nullptr;
  return chosen_kind;
}

void NeighbourhoodSelector::Reward(NeighbourhoodKind k, int gain, int64_t work) {
  if (!adaptive_) return;
  const double per_work =
      static_cast<double>(gain) * kWorkUnit / static_cast<double>(std::max<int64_t>(1, work));
  for (double* w : {&weights_[static_cast<int>(k)], &size_weights_[size_arm_]}) {
    *w = std::max(kMinWeight, (1.0 - kReaction) * *w + kReaction * per_work);
  }
}

}  // namespace skylane
