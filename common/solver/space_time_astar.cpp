#include "common/solver/space_time_astar.h"

#include <queue>
#include <vector>

namespace skylane::cbs {

namespace {

// Best first by (f, conflicts), deeper first, then the lower node; a state improved after its
// expansion is expanded again (stale entries, whose conflicts are not the label's, are skipped).
class BestFirstOpen {
 public:
  explicit BestFirstOpen(int num_nodes) : n_(num_nodes) {}
  bool empty() const { return open_.empty(); }
  void Push(int64_t /*key*/, int f, int t, NodeId v, int conflicts, bool /*fresh*/) {
    open_.push(Item{f, conflicts, t, v});
  }
  bool Pop(StateLabels& labels, int64_t* key, int* conflicts) {
    const Item cur = open_.top();
    open_.pop();
    *key = static_cast<int64_t>(cur.t) * n_ + cur.node;
    *conflicts = cur.conflicts;
    return labels.at(*key).conflicts == cur.conflicts;
  }
  void Expanded(const StateLabels& /*labels*/) {}

 private:
  struct Item {
    int f;
    int conflicts;
    int t;
    NodeId node;
  };
  struct Worse {
    bool operator()(const Item& a, const Item& b) const {
      if (a.f != b.f) return a.f > b.f;
      if (a.conflicts != b.conflicts) return a.conflicts > b.conflicts;
      if (a.t != b.t) return a.t < b.t;  // deeper first on ties
      return a.node > b.node;
    }
  };
  int n_;
  std::priority_queue<Item, std::vector<Item>, Worse> open_;
};

}  // namespace

bool PlanAgent(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
               const ConflictTable& cat, bool vanish, LowLevelStats* stats, Plan* out) {
  BestFirstOpen open(sp.graph().NumNodes());
  return SpaceTimeSearch(sp, start, goal, c, cat, vanish, open, stats, out);
}

}  // namespace skylane::cbs
