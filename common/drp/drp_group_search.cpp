#include "common/drp/drp_group_search.h"

#include <algorithm>
#include <array>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/core/cpu_clock.h"

namespace skylane {
namespace {

constexpr int kNoLabel = -1;
constexpr uint64_t kEmptyKey = ~uint64_t{0};

struct Label {
  std::array<uint16_t, DrpGroupSearch::kMaxDrones> place{};
  int16_t t = 0;
  int16_t arrived_sum = 0;  // A: the arrival steps of the drones arrived so far
  int32_t parent = kNoLabel;
  int32_t next = kNoLabel;  // the next label of the same places
  bool dead = false;        // dominated by a later label
};

// Open addressing from the packed places to the first label of those places.
class LabelTable {
 public:
  LabelTable() { Resize(1 << 12); }
  int32_t* Find(uint64_t key) {
    size_t i = Hash(key) & mask_;
    while (keys_[i] != kEmptyKey && keys_[i] != key) i = (i + 1) & mask_;
    if (keys_[i] == kEmptyKey) {
      if (2 * (used_ + 1) > keys_.size()) {
        Resize(2 * keys_.size());
        return Find(key);
      }
      keys_[i] = key;
      heads_[i] = kNoLabel;
      ++used_;
    }
    return &heads_[i];
  }

 private:
  static size_t Hash(uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<size_t>(k);
  }
  void Resize(size_t n) {
    std::vector<uint64_t> keys(n, kEmptyKey);
    std::vector<int32_t> heads(n, kNoLabel);
    const size_t mask = n - 1;
    for (size_t j = 0; j < keys_.size(); ++j) {
      if (keys_[j] == kEmptyKey) continue;
      size_t i = Hash(keys_[j]) & mask;
      while (keys[i] != kEmptyKey) i = (i + 1) & mask;
      keys[i] = keys_[j];
      heads[i] = heads_[j];
    }
    keys_.swap(keys);
    heads_.swap(heads);
    mask_ = mask;
  }
  std::vector<uint64_t> keys_;
  std::vector<int32_t> heads_;
  size_t mask_ = 0;
  size_t used_ = 0;
};

}  // namespace

DrpGroupSearch::DrpGroupSearch(const DrpPlaces& places)
    : places_(places), np_(static_cast<size_t>(places.size())) {
  if (np_ >= 0xFFFF) {
    throw std::invalid_argument("DrpGroupSearch: " + std::to_string(np_) +
                                " places (at most 65534)");
  }
  collide_.assign((np_ * np_ + 63) / 64, 0);
  for (size_t p = 0; p < np_; ++p) {
    for (int q : places.Near(static_cast<int>(p))) {
      const size_t i = p * np_ + static_cast<size_t>(q);
      collide_[i >> 6] |= uint64_t{1} << (i & 63);
    }
  }
}

DrpGroupResult DrpGroupSearch::Solve(const std::vector<NodeId>& starts,
                                     const std::vector<NodeId>& goals,
                                     const DrpGroupOptions& options) const {
  const int n = static_cast<int>(starts.size());
  if (n < 1 || n > kMaxDrones || goals.size() != starts.size()) {
    throw std::invalid_argument("DrpGroupSearch::Solve: " + std::to_string(n) + " drones (1 to " +
                                std::to_string(kMaxDrones) + ", as many goals as starts)");
  }
  const Graph& graph = places_.flights().graph();
  for (int i = 0; i < n; ++i) {
    if (!graph.ValidNode(starts[i]) || !graph.ValidNode(goals[i])) {
      throw std::invalid_argument("DrpGroupSearch::Solve: drone " + std::to_string(i) +
                                  ": start or goal is not a node");
    }
  }
  const int horizon = options.time_limit;
  const int np = static_cast<int>(np_);
  int bits = 1;
  while ((size_t{1} << bits) <= np_) ++bits;
  if (n * bits > 64) {
    throw std::invalid_argument("DrpGroupSearch::Solve: " + std::to_string(n) + " drones of " +
                                std::to_string(np) + " places do not fit a 64-bit key");
  }
  DrpGroupResult result;
  // Fewest steps from every place to each drone's goal (the horizon where it cannot reach it).
  std::vector<std::vector<int16_t>> rest(n, std::vector<int16_t>(np));
  for (int i = 0; i < n; ++i) {
    for (int p = 0; p < np; ++p) {
      const int r = places_.Remaining(p, goals[i]);
      rest[i][p] = static_cast<int16_t>(r < 0 ? horizon : std::min(r, horizon));
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (Collide(starts[i], starts[j])) {  // collided before the first step: nothing is valid
        result.proven = true;
        result.lower_bound = std::numeric_limits<int>::max();
        return result;
      }
    }
  }
  std::vector<Label> labels;
  LabelTable table;
  std::vector<std::vector<int32_t>> buckets(static_cast<size_t>(n) * horizon + 1);
  auto key_of = [&](const Label& l) {
    uint64_t k = 0;
    for (int i = 0; i < n; ++i) k = (k << bits) | l.place[i];
    return k;
  };
  auto arrived = [&](const Label& l, int i) { return places_.node(l.place[i]) == goals[i]; };
  auto f_of = [&](const Label& l) {
    int f = l.arrived_sum;
    for (int i = 0; i < n; ++i) {
      if (!arrived(l, i)) f += l.t + std::min<int>(rest[i][l.place[i]], horizon - l.t);
    }
    return f;
  };
  // Adds the label unless one of the same places dominates it; false when dropped.
  auto add = [&](const Label& l, int f) {
    int32_t* head = table.Find(key_of(l));
    for (int32_t k = *head; k != kNoLabel; k = labels[k].next) {
      Label& o = labels[k];
      if (o.dead) continue;
      if (o.t <= l.t && o.arrived_sum <= l.arrived_sum) return false;
      if (o.t >= l.t && o.arrived_sum >= l.arrived_sum) o.dead = true;
    }
    if (labels.size() >= static_cast<size_t>(std::numeric_limits<int32_t>::max())) return false;
    labels.push_back(l);
    labels.back().next = *head;
    *head = static_cast<int32_t>(labels.size() - 1);
    buckets[f].push_back(*head);
    return true;
  };
  {
    Label root;
    for (int i = 0; i < n; ++i) {
      root.place[i] = static_cast<uint16_t>(starts[i]);
      if (starts[i] == goals[i])
        root.arrived_sum = static_cast<int16_t>(root.arrived_sum + horizon);
    }
    const int f = f_of(root);
    if (options.upper_bound > 0 && f >= options.upper_bound) {
      result.proven = true;
      result.lower_bound = options.upper_bound;
      return result;
    }
    add(root, f);
  }
  const double cpu0 = options.cpu_seconds > 0 ? ThreadCpuMs() : 0;
  std::array<std::vector<int>, kMaxDrones> succ;
  std::array<size_t, kMaxDrones> pick{};
  int f = 0;
  int32_t goal = kNoLabel;
  // A label stands for its places from its step on (a later one of the same places is dropped),
  // so "everybody waits to the time limit" is taken here: the cheapest such end seen so far.
  int best_final = std::numeric_limits<int>::max();
  int32_t final_label = kNoLabel;
  bool stopped = false;
  while (true) {
    while (f < static_cast<int>(buckets.size()) && buckets[f].empty()) ++f;
    if (best_final <= f) {
      goal = final_label;
      f = best_final;
      break;
    }
    if (f == static_cast<int>(buckets.size())) break;
    const int32_t id = buckets[f].back();
    if (labels[id].dead) {
      buckets[f].pop_back();
      continue;
    }
    const Label cur = labels[id];
    int unarrived = 0;
    for (int i = 0; i < n; ++i) unarrived += arrived(cur, i) ? 0 : 1;
    if (unarrived == 0 || cur.t == horizon) {
      goal = id;
      break;
    }
    if (static_cast<int64_t>(labels.size()) >= options.max_labels ||
        (options.cpu_seconds > 0 && (result.expanded & 1023) == 0 &&
         ThreadCpuMs() - cpu0 > 1e3 * options.cpu_seconds)) {
      stopped = true;
      break;
    }
    buckets[f].pop_back();
    ++result.expanded;
    const int final_cost = cur.arrived_sum + unarrived * horizon;
    if (final_cost < best_final && (options.upper_bound <= 0 || final_cost < options.upper_bound)) {
      best_final = final_cost;
      final_label = id;
    }
    for (int i = 0; i < n; ++i) {
      const int p = cur.place[i];
      succ[i].assign(1, p);
      if (arrived(cur, i)) continue;
      if (places_.node(p) == kNoNode) {
        succ[i].push_back(places_.next(p));
      } else {
        for (int q : places_.first(places_.node(p))) succ[i].push_back(q);
      }
    }
    pick.fill(0);
    while (true) {
      Label next;
      next.t = static_cast<int16_t>(cur.t + 1);
      next.arrived_sum = cur.arrived_sum;
      next.parent = id;
      bool ok = true;
      for (int i = 0; i < n && ok; ++i) {
        const int q = succ[i][pick[i]];
        next.place[i] = static_cast<uint16_t>(q);
        for (int j = 0; j < i && ok; ++j) ok = !Collide(q, next.place[j]);
        if (ok && !arrived(cur, i) && places_.node(q) == goals[i]) {
          next.arrived_sum = static_cast<int16_t>(next.arrived_sum + next.t);
        }
      }
      if (ok) {
        const int nf = f_of(next);
        if (options.upper_bound <= 0 || nf < options.upper_bound) add(next, nf);
      }
      int i = 0;
      while (i < n && ++pick[i] == succ[i].size()) pick[i++] = 0;
      if (i == n) break;
    }
  }
  result.labels = static_cast<int64_t>(labels.size());
  if (stopped) {
    f = std::min(f, best_final);
    result.lower_bound = options.upper_bound > 0 ? std::min(f, options.upper_bound) : f;
    return result;
  }
  result.proven = true;
  if (goal == kNoLabel) {  // nothing cheaper than the upper bound (or nothing at all)
    result.lower_bound =
        options.upper_bound > 0 ? options.upper_bound : std::numeric_limits<int>::max();
    return result;
  }
  result.lower_bound = f;
  std::vector<int32_t> chain;
  for (int32_t k = goal; k != kNoLabel; k = labels[k].parent) chain.push_back(k);
  std::reverse(chain.begin(), chain.end());
  result.tracks.assign(n, DrpTrack{});
  for (int i = 0; i < n; ++i) {
    DrpTrack& tr = result.tracks[i];
    tr.places.assign(horizon + 1, labels[chain.back()].place[i]);
    for (size_t t = 0; t < chain.size(); ++t) tr.places[t] = labels[chain[t]].place[i];
    if (starts[i] != goals[i]) {
      for (size_t t = 1; t < chain.size(); ++t) {
        if (places_.node(tr.places[t]) == goals[i]) {
          tr.arrival = static_cast<int>(t);
          break;
        }
      }
    }
  }
  return result;
}

}  // namespace skylane
