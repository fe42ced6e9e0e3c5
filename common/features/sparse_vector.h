// A sparse vector of floats: the indices and values of its non-zero entries, in the order added.
#pragma once

#include <cstdint>
#include <vector>

namespace skylane {

// The type of a feature value (the network's scalar: common/learn checks that they are the same).
using SparseScalar = float;

// τ is almost all zeros (~20 of ~2,000 entries at aoba43), so it is kept as its non-zero entries.
struct SparseVector {
  std::vector<uint32_t> index;
  std::vector<SparseScalar> value;
  void Clear() {
    index.clear();
    value.clear();
  }
  void Add(uint32_t i, SparseScalar v) {
    index.push_back(i);
    value.push_back(v);
  }
  int nnz() const { return static_cast<int>(index.size()); }
  bool operator==(const SparseVector&) const = default;
};

}  // namespace skylane
