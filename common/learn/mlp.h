// A multilayer perceptron (ReLU hidden layers, linear output) in Eigen, with a dense reference
// path and a sparse-input path whose first layer touches only the non-zero input columns.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace skylane {

using MlpScalar = float;
using MlpMatrix = Eigen::Matrix<MlpScalar, Eigen::Dynamic, Eigen::Dynamic>;  // column-major
using MlpVector = Eigen::Matrix<MlpScalar, Eigen::Dynamic, 1>;

// A batch of sparse input vectors in compressed form: sample s owns the entries
// [row_begin[s], row_begin[s+1]) of `index` / `value`. Indices may repeat (values then add up).
struct SparseBatch {
  int dim = 0;
  std::vector<int> row_begin = {0};
  std::vector<int> index;
  std::vector<MlpScalar> value;

  int size() const { return static_cast<int>(row_begin.size()) - 1; }
  void Clear(int new_dim) {
    dim = new_dim;
    row_begin.assign(1, 0);
    index.clear();
    value.clear();
  }
  void Add(int i, MlpScalar v) {
    index.push_back(i);
    value.push_back(v);
  }
  void EndRow() { row_begin.push_back(static_cast<int>(index.size())); }
  MlpMatrix ToDense() const;  // dim x size(), for the reference path and tests
};

// One fully connected layer: y = w x + b, w is (out x in).
struct MlpLayer {
  MlpMatrix w;
  MlpVector b;
};

// Gradients with the shapes of the layers. For a sparse-input backward pass only the columns of
// dw[0] listed in `touched` are written (the rest stay zero); `dense_first` says all of them are.
struct MlpGradients {
  std::vector<MlpMatrix> dw;
  std::vector<MlpVector> db;
  std::vector<int> touched;  // distinct first-layer input columns with a (possibly) non-zero grad
  bool dense_first = true;
  std::vector<uint8_t> marked;  // marked[j] != 0 when j is in `touched`
  void Zero();  // zeroes what the last backward pass wrote (cheap after a sparse pass)
};

// The gradient of the loss with respect to one output per sample: d loss / d out(row[s], s).
// This is the shape of a DQN update (only Q(τ, a) of the taken action enters the loss).
struct SelectedOutputGrad {
  std::vector<int> row;
  std::vector<MlpScalar> value;
};

class Mlp {
 public:
  Mlp() = default;
  // sizes = {input, hidden..., output}; He-uniform weights, zero biases, from `seed`.
  Mlp(std::vector<int> sizes, uint64_t seed);

  const std::vector<int>& sizes() const { return sizes_; }
  int input_size() const { return sizes_.front(); }
  int output_size() const { return sizes_.back(); }
  int num_layers() const { return static_cast<int>(layers_.size()); }
  std::vector<MlpLayer>& layers() { return layers_; }
  const std::vector<MlpLayer>& layers() const { return layers_; }
  int64_t NumParameters() const;
  MlpGradients MakeGradients() const;

  // Activations kept for the backward pass: act[l] = output of layer l (after ReLU for hidden
  // layers, linear for the last); act[-1] is the network output.
  struct Cache {
    std::vector<MlpMatrix> act;
  };

  // Dense reference path: x is (input x batch); returns (output x batch).
  MlpMatrix Forward(const MlpMatrix& x, Cache* cache = nullptr) const;
  // Sparse path: identical results, first layer costs O(nnz * hidden) instead of O(in * hidden).
  MlpMatrix Forward(const SparseBatch& x, Cache* cache = nullptr) const;
  // Sparse path up to and including the last hidden layer; the output layer is left to the
  // caller (OutputAt), so a DQN can evaluate only the actions it needs. Fills cache->act for
  // layers 0..L-2. Requires at least one hidden layer.
  const MlpMatrix& ForwardHidden(const SparseBatch& x, Cache* cache) const;
  // out(row, s) of the output layer from the last hidden activations `h` (hidden x batch).
  MlpScalar OutputAt(const MlpMatrix& h, int s, int row) const;

  // Dense reference backward: accumulates into g (call g.Zero() first) the gradient of a loss
  // whose derivative with respect to the output is d_out (output x batch).
  void Backward(const MlpMatrix& x, const Cache& cache, const MlpMatrix& d_out,
                MlpGradients* g) const;
  // Sparse-input backward with a full d_out.
  void Backward(const SparseBatch& x, const Cache& cache, const MlpMatrix& d_out,
                MlpGradients* g) const;
  // Sparse-input backward when only one output per sample has a non-zero derivative
  // (cache may come from ForwardHidden: the output activations are not needed).
  void Backward(const SparseBatch& x, const Cache& cache, const SelectedOutputGrad& d_out,
                MlpGradients* g) const;

  bool operator==(const Mlp& other) const;

 private:
  void FirstLayerSparse(const SparseBatch& x, MlpMatrix* z) const;
  void BackwardFromLast(const Cache& cache, MlpMatrix delta, int from, MlpGradients* g,
                        MlpMatrix* d_first) const;
  void FirstLayerGradSparse(const SparseBatch& x, const MlpMatrix& delta0, MlpGradients* g) const;

  std::vector<int> sizes_;
  std::vector<MlpLayer> layers_;
};

}  // namespace skylane
