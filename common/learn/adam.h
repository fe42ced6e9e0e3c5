// The Adam optimiser for an Mlp, with a lazy (sparse) update of the first layer's columns.
#pragma once

#include <cstdint>
#include <vector>

#include "common/learn/byte_io.h"
#include "common/learn/mlp.h"

namespace skylane {

struct AdamConfig {
  double learning_rate = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  // Lazy: after a sparse-input backward pass only the touched first-layer columns are updated
  // (their moments too), as TensorFlow's LazyAdam does; untouched columns keep their moments.
  // With lazy = false every parameter takes a step (exact Adam, O(|input| * hidden) per step).
  bool lazy = true;
  double max_grad_norm = 0.0;  // > 0: clip the global gradient norm to this value
};

class Adam {
 public:
  Adam() = default;
  Adam(const Mlp& net, AdamConfig config);

  // One step on `net` with gradients `g` (the mean-loss gradient). Does not zero `g`.
  void Step(const MlpGradients& g, Mlp* net);

  const AdamConfig& config() const { return config_; }
  void set_learning_rate(double lr) { config_.learning_rate = lr; }
  int64_t steps() const { return t_; }
  // Moments and step count, for checkpoints.
  void Save(ByteWriter* w) const;
  void Load(ByteReader* r);

 private:
  AdamConfig config_;
  int64_t t_ = 0;
  std::vector<MlpMatrix> mw_, vw_;
  std::vector<MlpVector> mb_, vb_;
};

}  // namespace skylane
