// The learning drone's input τ (docs/LEARNING.md, paper §4.2): coll(V), one-hot own start and goal,
// the |V|x|V| starts/goals matrix and the observation block, as a sparse vector (docs/LEARNING.md).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/features/sparse_vector.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane {

// Which actions a drone AT node u may take when masking is on.
enum class ActionMask : uint8_t {
  kNone,       // every node (a non-neighbour waits, as in the paper)
  kNeighbors,  // u itself (wait) and its neighbours
  kUnblocked,  // u and the neighbours the search module does not block (coll(V) > -1)
};
ActionMask ParseActionMask(const std::string& text);  // "none" | "neighbors" | "unblocked"
const char* ToString(ActionMask m);

// Block offsets of τ for a map of n nodes (all blocks start at these indices):
//   coll   [0, n)          coll(V) + 1: on-path neighbour 1, detour/wait 1 - extra/β, else 0
//   start  [n, 2n)         one-hot own start
//   goal   [2n, 3n)        one-hot own goal
//   tasks  [3n, 3n + n^2)  entry start_j * n + goal_j is 1 for every active drone j (self too)
//   self   [3n+n^2, 4n+n^2)  own position: 1 at u when AT u; ON u->v after p of k steps:
//                            1 - p/k at u and p/k at v
//   others [4n+n^2, 5n+n^2)  the same for every other active drone, summed
//   hint   [5n+n^2, 6n+n^2)  optional (search_hint): one-hot of the search module's own decision
//   drones [base, base + 2n·k)  optional (drone_blocks = k): for the k other drones after self in
//                            id order (self+1, self+2, ... modulo the drone count), each one's
//                            position (as in self) and one-hot goal, zero once it is not active;
//                            base = the size without them. The others block sums positions and
//                            loses which drone is where; these keep it.
struct EncoderLayout {
  int num_nodes = 0;
  bool search_hint = false;
  int drone_blocks = 0;
  int coll() const { return 0; }
  int start() const { return num_nodes; }
  int goal() const { return 2 * num_nodes; }
  int tasks() const { return 3 * num_nodes; }
  int self() const { return 3 * num_nodes + num_nodes * num_nodes; }
  int others() const { return 4 * num_nodes + num_nodes * num_nodes; }
  int hint() const { return 5 * num_nodes + num_nodes * num_nodes; }
  int drones() const { return (search_hint ? 6 : 5) * num_nodes + num_nodes * num_nodes; }
  int drone_position(int k) const { return drones() + 2 * num_nodes * k; }
  int drone_goal(int k) const { return drone_position(k) + num_nodes; }
  int size() const { return drones() + 2 * num_nodes * drone_blocks; }
};

// The most other drones an encoder gives blocks of their own.
constexpr int kMaxDroneBlocks = 64;

class Encoder {
 public:
  // `search` computes coll(V); it must be built on the same map.
  // Throws std::invalid_argument unless 0 <= drone_blocks <= kMaxDroneBlocks.
  Encoder(std::shared_ptr<const SearchPolicy> search, ActionMask mask, bool search_hint = false,
          int drone_blocks = 0);
  virtual ~Encoder() = default;

  // What the metadata of a network trained on this τ calls it ("tau-v1"), and the rules whose
  // positions it reads (a DRP encoder, common/features/drp_encoder.h, places drones by DRP points).
  virtual const char* name() const { return "tau-v1"; }
  virtual RuleSetKind rules() const { return RuleSetKind::kSkylane; }

  const EncoderLayout& layout() const { return layout_; }
  int size() const { return layout_.size(); }
  int num_nodes() const { return layout_.num_nodes; }
  ActionMask mask() const { return mask_; }
  const SearchPolicy& search() const { return *search_; }

  // τ for obs.self (entries in increasing index order, zeros omitted), and the valid actions
  // under the mask (empty for kNone). `coll_out`, if given, receives coll(V).
  void Encode(const Observation& obs, SparseVector* tau, std::vector<int>* valid,
              std::vector<double>* coll_out = nullptr) const;

 protected:
  // Adds drone j's position to the block at `offset` (entries accumulate in `acc`, keyed by
  // index): 1 at u when AT u; ON u->v after p of k steps, 1 - p/k at u and p/k at v.
  virtual void AddPosition(const Observation& obs, DroneId j, int offset,
                           std::map<int, double>* acc) const;
  // True when drone d is placed in the position blocks: active drones (arrived ones vanished).
  virtual bool OnMap(const DroneState& d) const { return d.Active(); }

 private:
  std::shared_ptr<const SearchPolicy> search_;
  EncoderLayout layout_;
  ActionMask mask_;
};

}  // namespace skylane
