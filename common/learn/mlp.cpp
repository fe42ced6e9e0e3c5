#include "common/learn/mlp.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/core/rng.h"
#include "common/learn/mlp_kernels.h"

namespace skylane {

MlpMatrix SparseBatch::ToDense() const {
  MlpMatrix x = MlpMatrix::Zero(dim, size());
  for (int s = 0; s < size(); ++s) {
    for (int k = row_begin[s]; k < row_begin[s + 1]; ++k) x(index[k], s) += value[k];
  }
  return x;
}

void MlpGradients::Zero() {
  if (dw.empty()) return;
  if (dense_first) {
    dw[0].setZero();
  } else {
    for (int j : touched) dw[0].col(j).setZero();
  }
  for (int j : touched) marked[j] = 0;
  touched.clear();
  dense_first = false;
  for (size_t l = 1; l < dw.size(); ++l) dw[l].setZero();
  for (auto& b : db) b.setZero();
}

Mlp::Mlp(std::vector<int> sizes, uint64_t seed) : sizes_(std::move(sizes)) {
  if (sizes_.size() < 2) throw std::invalid_argument("Mlp: need at least input and output sizes");
  for (int s : sizes_) {
    if (s <= 0)
      throw std::invalid_argument("Mlp: layer size must be > 0, got " + std::to_string(s));
  }
  Rng rng(MixSeed(seed, 0x6d6c70));
  for (size_t l = 0; l + 1 < sizes_.size(); ++l) {
    const int in = sizes_[l];
    const int out = sizes_[l + 1];
    MlpLayer layer;
    layer.w.resize(out, in);
    layer.b = MlpVector::Zero(out);
    const double limit = std::sqrt(6.0 / in);  // He-uniform, for ReLU
    for (int j = 0; j < in; ++j) {
      for (int i = 0; i < out; ++i) {
        layer.w(i, j) = static_cast<MlpScalar>((2.0 * rng.UniformReal() - 1.0) * limit);
      }
    }
    layers_.push_back(std::move(layer));
  }
}

int64_t Mlp::NumParameters() const {
  int64_t n = 0;
  for (const auto& l : layers_) n += l.w.size() + l.b.size();
  return n;
}

MlpGradients Mlp::MakeGradients() const {
  MlpGradients g;
  for (const auto& l : layers_) {
    g.dw.push_back(MlpMatrix::Zero(l.w.rows(), l.w.cols()));
    g.db.push_back(MlpVector::Zero(l.b.size()));
  }
  g.dense_first = false;
  g.marked.assign(input_size(), 0);
  return g;
}

namespace {

void Relu(MlpMatrix* z) { *z = z->cwiseMax(MlpScalar(0)); }

void CheckInput(int dim, int expected) {
  if (dim != expected) {
    throw std::invalid_argument("Mlp: input size " + std::to_string(dim) +
                                " != " + std::to_string(expected));
  }
}

}  // namespace

MlpMatrix Mlp::Forward(const MlpMatrix& x, Cache* cache) const {
  CheckInput(static_cast<int>(x.rows()), input_size());
  Cache local;
  Cache& c = cache ? *cache : local;
  c.act.resize(layers_.size());
  const MlpMatrix* in = &x;
  for (size_t l = 0; l < layers_.size(); ++l) {
    MlpMatrix& z = c.act[l];
    z.noalias() = layers_[l].w * *in;
    z.colwise() += layers_[l].b;
    if (l + 1 < layers_.size()) Relu(&z);
    in = &z;
  }
  return c.act.back();
}

void Mlp::FirstLayerSparse(const SparseBatch& x, MlpMatrix* z) const {
  CheckInput(x.dim, input_size());
  const MlpLayer& first = layers_[0];
  const int batch = x.size();
  z->resize(first.w.rows(), batch);
  for (int s = 0; s < batch; ++s) {
    const int begin = x.row_begin[s];
    kernels::SparseColumnSum(first.w.data(), static_cast<int>(first.w.rows()),
                             x.index.data() + begin, x.value.data() + begin,
                             x.row_begin[s + 1] - begin, first.b.data(), z->col(s).data());
  }
}

MlpMatrix Mlp::Forward(const SparseBatch& x, Cache* cache) const {
  Cache local;
  Cache& c = cache ? *cache : local;
  c.act.resize(layers_.size());
  FirstLayerSparse(x, &c.act[0]);
  if (layers_.size() > 1) Relu(&c.act[0]);
  for (size_t l = 1; l < layers_.size(); ++l) {
    MlpMatrix& z = c.act[l];
    z.noalias() = layers_[l].w * c.act[l - 1];
    z.colwise() += layers_[l].b;
    if (l + 1 < layers_.size()) Relu(&z);
  }
  return c.act.back();
}

const MlpMatrix& Mlp::ForwardHidden(const SparseBatch& x, Cache* cache) const {
  if (layers_.size() < 2) throw std::logic_error("Mlp::ForwardHidden: no hidden layer");
  cache->act.resize(layers_.size());
  FirstLayerSparse(x, &cache->act[0]);
  Relu(&cache->act[0]);
  for (size_t l = 1; l + 1 < layers_.size(); ++l) {
    MlpMatrix& z = cache->act[l];
    z.noalias() = layers_[l].w * cache->act[l - 1];
    z.colwise() += layers_[l].b;
    Relu(&z);
  }
  return cache->act[layers_.size() - 2];
}

MlpScalar Mlp::OutputAt(const MlpMatrix& h, int s, int row) const {
  const MlpLayer& last = layers_.back();
  return last.w.row(row).dot(h.col(s)) + last.b(row);
}

// delta = d loss / d z of layer `from` (pre-activation), (size x batch). Propagates down to the
// first layer, accumulating the gradients of layers from..1, and returns in d_first the delta
// of layer 0 (its pre-activation gradient).
void Mlp::BackwardFromLast(const Cache& cache, MlpMatrix delta, int from, MlpGradients* g,
                           MlpMatrix* d_first) const {
  for (int l = from; l >= 1; --l) {
    const MlpMatrix& a_prev = cache.act[l - 1];
    g->dw[l].noalias() += delta * a_prev.transpose();
    g->db[l] += delta.rowwise().sum();
    MlpMatrix d_prev = layers_[l].w.transpose() * delta;
    d_prev = d_prev.cwiseProduct((a_prev.array() > MlpScalar(0)).cast<MlpScalar>().matrix());
    delta = std::move(d_prev);
  }
  *d_first = std::move(delta);
}

void Mlp::FirstLayerGradSparse(const SparseBatch& x, const MlpMatrix& delta0,
                               MlpGradients* g) const {
  auto& dw0 = g->dw[0];
  const int h = static_cast<int>(dw0.rows());
  for (int s = 0; s < x.size(); ++s) {
    const float* d = delta0.col(s).data();
    for (int k = x.row_begin[s]; k < x.row_begin[s + 1]; ++k) {
      const int j = x.index[k];
      if (!g->marked[j]) {
        g->marked[j] = 1;
        g->touched.push_back(j);
      }
      kernels::Axpy(x.value[k], d, dw0.col(j).data(), h);
    }
    g->db[0] += delta0.col(s);
  }
}

void Mlp::Backward(const MlpMatrix& x, const Cache& cache, const MlpMatrix& d_out,
                   MlpGradients* g) const {
  CheckInput(static_cast<int>(x.rows()), input_size());
  MlpMatrix delta0;
  BackwardFromLast(cache, d_out, num_layers() - 1, g, &delta0);
  g->dw[0].noalias() += delta0 * x.transpose();
  g->db[0] += delta0.rowwise().sum();
  g->dense_first = true;
}

void Mlp::Backward(const SparseBatch& x, const Cache& cache, const MlpMatrix& d_out,
                   MlpGradients* g) const {
  MlpMatrix delta0;
  BackwardFromLast(cache, d_out, num_layers() - 1, g, &delta0);
  FirstLayerGradSparse(x, delta0, g);
}

void Mlp::Backward(const SparseBatch& x, const Cache& cache, const SelectedOutputGrad& d_out,
                   MlpGradients* g) const {
  const int last = num_layers() - 1;
  const int batch = x.size();
  if (static_cast<int>(d_out.row.size()) != batch ||
      static_cast<int>(d_out.value.size()) != batch) {
    throw std::invalid_argument("Mlp::Backward: one selected output per sample expected");
  }
  if (last == 0) {
    MlpMatrix delta0 = MlpMatrix::Zero(output_size(), batch);
    for (int s = 0; s < batch; ++s) delta0(d_out.row[s], s) = d_out.value[s];
    FirstLayerGradSparse(x, delta0, g);
    return;
  }
  // Output layer: only row r_s of the delta is non-zero in column s.
  const MlpMatrix& h = cache.act[last - 1];
  const MlpLayer& out = layers_[last];
  MlpMatrix delta(h.rows(), batch);
  for (int s = 0; s < batch; ++s) {
    const int r = d_out.row[s];
    const MlpScalar v = d_out.value[s];
    g->dw[last].row(r).noalias() += v * h.col(s).transpose();
    g->db[last](r) += v;
    delta.col(s) = v * out.w.row(r).transpose();
  }
  delta = delta.cwiseProduct((h.array() > MlpScalar(0)).cast<MlpScalar>().matrix());
  MlpMatrix delta0;
  BackwardFromLast(cache, std::move(delta), last - 1, g, &delta0);
  FirstLayerGradSparse(x, delta0, g);
}

bool Mlp::operator==(const Mlp& other) const {
  if (sizes_ != other.sizes_) return false;
  for (size_t l = 0; l < layers_.size(); ++l) {
    if (layers_[l].w != other.layers_[l].w || layers_[l].b != other.layers_[l].b) return false;
  }
  return true;
}

}  // namespace skylane
