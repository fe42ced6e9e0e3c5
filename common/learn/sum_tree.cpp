#include "common/learn/sum_tree.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace skylane {

SumTree::SumTree(int capacity) : capacity_(capacity) {
  if (capacity <= 0) {
    throw std::invalid_argument("SumTree: capacity must be > 0, got " + std::to_string(capacity));
  }
  while (leaves_ < capacity) leaves_ *= 2;
  nodes_.assign(2 * static_cast<size_t>(leaves_), 0.0);
}

void SumTree::Set(int i, double priority) {
  if (i < 0 || i >= capacity_) {
    throw std::invalid_argument("SumTree::Set: index " + std::to_string(i) + " outside 0.." +
                                std::to_string(capacity_ - 1));
  }
  if (!(priority >= 0.0) || !std::isfinite(priority)) {
    throw std::invalid_argument("SumTree::Set: priority must be finite and >= 0, got " +
                                std::to_string(priority));
  }
  size_t k = static_cast<size_t>(leaves_ + i);
  nodes_[k] = priority;
  // Recompute the sums on the path (no running deltas, so no drift from rounding).
  for (k /= 2; k >= 1; k /= 2) nodes_[k] = nodes_[2 * k] + nodes_[2 * k + 1];
}

int SumTree::Find(double prefix) const {
  if (!(Total() > 0.0)) throw std::logic_error("SumTree::Find: every priority is 0");
  if (prefix < 0.0) prefix = 0.0;
  size_t k = 1;
  while (k < static_cast<size_t>(leaves_)) {
    const double left = nodes_[2 * k];
    // Go left while the prefix falls inside the left subtree; never into an empty subtree.
    if ((prefix < left && left > 0.0) || nodes_[2 * k + 1] <= 0.0) {
      k = 2 * k;
    } else {
      prefix -= left;
      k = 2 * k + 1;
    }
  }
  return static_cast<int>(k) - leaves_;
}

void SumTree::Clear() { std::fill(nodes_.begin(), nodes_.end(), 0.0); }

}  // namespace skylane
