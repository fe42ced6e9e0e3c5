#include "common/solver/focal_astar.h"

#include <climits>
#include <cmath>
#include <set>
#include <tuple>
#include <utility>

namespace skylane::cbs {

namespace {

// open: every unexpanded state by (f, key); f = t + h is fixed per state. focal: the states with
// f <= weight * f_min by (conflicts, f, deeper first, key); stale entries are skipped. An
// expanded state is closed.
class FocalOpen {
 public:
  FocalOpen(double weight, int num_nodes, int f_start)
      : weight_(weight), n_(num_nodes), f_min_(f_start) {}
  bool empty() const { return open_.empty(); }
  void Push(int64_t key, int f, int t, NodeId /*v*/, int conflicts, bool fresh) {
    if (fresh) open_.emplace(f, key);
    if (f <= Limit(f_min_)) focal_.emplace(conflicts, f, -t, key);
  }
  bool Pop(StateLabels& labels, int64_t* key, int* conflicts) {
    const int new_min = open_.begin()->first;
    if (new_min > f_min_) {
      for (auto it = open_.upper_bound({Limit(f_min_), INT64_MAX});
           it != open_.end() && it->first <= Limit(new_min); ++it) {
        focal_.emplace(labels.at(it->second).conflicts, it->first,
                       -static_cast<int>(it->second / n_), it->second);
      }
      f_min_ = new_min;
    }
    const auto [conf, f, neg_t, k] = *focal_.begin();
    focal_.erase(focal_.begin());
    StateLabel& label = labels.at(k);
    if (label.closed || label.conflicts != conf) return false;  // stale
    label.closed = true;
    open_.erase({f, k});
    *key = k;
    *conflicts = conf;
    return true;
  }
  void Expanded(const StateLabels& labels) {
    if (focal_.empty() && !open_.empty()) {
      const auto& [of, ok] = *open_.begin();
      focal_.emplace(labels.at(ok).conflicts, of, -static_cast<int>(ok / n_), ok);
    }
  }
  int f_min() const { return f_min_; }

 private:
  int Limit(int f_min) const {
    return static_cast<int>(std::floor(weight_ * static_cast<double>(f_min) + 1e-9));
  }
  double weight_;
  int n_;
  int f_min_;
  std::set<std::pair<int, int64_t>> open_;
  std::set<std::tuple<int, int, int, int64_t>> focal_;
};

}  // namespace

bool PlanAgentFocal(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
                    const ConflictTable& cat, bool vanish, double weight, LowLevelStats* stats,
                    Plan* out, int* lower_bound) {
  FocalOpen open(weight, sp.graph().NumNodes(), sp.DistancesTo(goal)[start]);
  if (!SpaceTimeSearch(sp, start, goal, c, cat, vanish, open, stats, out)) return false;
  *lower_bound = open.f_min();
  return true;
}

}  // namespace skylane::cbs
