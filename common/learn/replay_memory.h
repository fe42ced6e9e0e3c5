// A fixed-capacity ring buffer of DQN transitions that stores the sparse input τ compactly.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "common/core/rng.h"
#include "common/features/sparse_vector.h"
#include "common/learn/mlp.h"

namespace skylane {

static_assert(std::is_same_v<SparseScalar, MlpScalar>,
              "a sparse feature vector is a row of the network's input as it is");

// Appends v as one more row of `batch`.
void AppendRow(const SparseVector& v, SparseBatch* batch);

// (τ, a, r, τ') with the bootstrap factor: y = reward + discount * max_a' Q(τ', a').
// discount is 0 past a terminal (no bootstrap), γ^k-style values for multi-step transitions.
struct Transition {
  SparseVector state;
  int action = 0;
  float reward = 0.0f;
  float discount = 0.0f;
  SparseVector next;
  std::vector<int> next_valid;  // actions allowed in τ' (used with action masking)
  // Actions allowed in τ itself: kept for demonstrations only (the large-margin loss compares
  // the teacher's action with every other allowed one); empty for the learner's own transitions.
  std::vector<int> valid;
  // Demonstrations only: the teacher's action for τ when the drone took another one (a DAgger
  // label: the TD loss is on `action`, the large-margin loss toward `expert`); -1 = `action`.
  int expert = -1;
  int margin_action() const { return expert >= 0 ? expert : action; }
  bool operator==(const Transition&) const = default;
};

class ReplayMemory {
 public:
  explicit ReplayMemory(int capacity = 50000);

  // Stores t, overwriting the oldest once full; returns the slot it went to (at(slot)).
  int Push(const Transition& t);
  int size() const { return static_cast<int>(size_); }
  int capacity() const { return static_cast<int>(capacity_); }
  const Transition& at(int i) const { return slots_[i]; }
  // `batch` indices drawn uniformly with replacement. Requires size() > 0.
  void Sample(int batch, Rng& rng, std::vector<int>* out) const;
  void Clear();

  // Byte form for checkpoints (little-endian, versioned); Deserialize throws on a bad buffer,
  // allocates only what the buffer holds (slots grow up to the capacity as transitions arrive)
  // and, when expected_capacity > 0, refuses any other capacity.
  std::string Serialize() const;
  static ReplayMemory Deserialize(const std::string& bytes, int expected_capacity = 0);

 private:
  size_t capacity_ = 0;
  std::vector<Transition> slots_;  // grows to capacity_ while the memory fills
  size_t size_ = 0;
  size_t next_ = 0;
  // The byte form's version: 1 unless the memory was read from a later version or holds a
  // transition with its own valid actions (then 2) or an expert label (then 3), so an older
  // buffer re-serialises to the same bytes.
  uint32_t version_ = 1;
};

}  // namespace skylane
