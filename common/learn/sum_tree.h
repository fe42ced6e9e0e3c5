// A sum tree over a fixed number of non-negative priorities: set one in O(log n), draw an index
// with probability proportional to its priority in O(log n) (prioritised replay's sampler).
#pragma once

#include <cstdint>
#include <vector>

namespace skylane {

class SumTree {
 public:
  explicit SumTree(int capacity);

  int capacity() const { return capacity_; }
  // Sets leaf i's priority (finite, >= 0); throws std::invalid_argument otherwise.
  void Set(int i, double priority);
  double Get(int i) const { return nodes_[leaves_ + i]; }
  double Total() const { return nodes_[1]; }
  // The leaf whose cumulative range [sum of the leaves before it, that + its priority) holds
  // `prefix`; prefix is clamped to [0, Total()), and a leaf of priority 0 is never returned
  // while Total() > 0. Requires Total() > 0.
  int Find(double prefix) const;
  void Clear();

 private:
  int capacity_ = 0;
  int leaves_ = 1;             // a power of two >= capacity: leaf i is node leaves_ + i
  std::vector<double> nodes_;  // 1-based heap layout; node k's children are 2k and 2k + 1
};

}  // namespace skylane
