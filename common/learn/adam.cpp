#include "common/learn/adam.h"

#include <cmath>

#include "common/learn/mlp_kernels.h"

namespace skylane {

Adam::Adam(const Mlp& net, AdamConfig config) : config_(config) {
  for (const auto& l : net.layers()) {
    mw_.push_back(MlpMatrix::Zero(l.w.rows(), l.w.cols()));
    vw_.push_back(MlpMatrix::Zero(l.w.rows(), l.w.cols()));
    mb_.push_back(MlpVector::Zero(l.b.size()));
    vb_.push_back(MlpVector::Zero(l.b.size()));
  }
}

namespace {

template <typename P, typename G, typename M>
void Update(P&& p, const G& g, M&& m, M&& v, float b1, float b2, float step, float eps,
            float scale) {
  kernels::AdamStep(p.data(), g.data(), m.data(), v.data(), static_cast<int>(p.size()), b1, b2,
                    step, eps, scale);
}

}  // namespace

void Adam::Step(const MlpGradients& g, Mlp* net) {
  ++t_;
  const float b1 = static_cast<float>(config_.beta1);
  const float b2 = static_cast<float>(config_.beta2);
  const double bc1 = 1.0 - std::pow(config_.beta1, static_cast<double>(t_));
  const double bc2 = 1.0 - std::pow(config_.beta2, static_cast<double>(t_));
  // Bias correction folded into the step size and epsilon (the usual efficient form).
  const float step = static_cast<float>(config_.learning_rate * std::sqrt(bc2) / bc1);
  const float eps = static_cast<float>(config_.epsilon * std::sqrt(bc2));
  const bool sparse_first = config_.lazy && !g.dense_first;

  float scale = 1.0f;
  if (config_.max_grad_norm > 0.0) {
    double sq = 0.0;
    if (sparse_first) {
      for (int j : g.touched) sq += g.dw[0].col(j).squaredNorm();
    } else {
      sq += g.dw[0].squaredNorm();
    }
    for (size_t l = 1; l < g.dw.size(); ++l) sq += g.dw[l].squaredNorm();
    for (const auto& b : g.db) sq += b.squaredNorm();
    const double norm = std::sqrt(sq);
    if (norm > config_.max_grad_norm) scale = static_cast<float>(config_.max_grad_norm / norm);
  }

  auto& layers = net->layers();
  for (size_t l = 0; l < layers.size(); ++l) {
    if (l == 0 && sparse_first) {
      for (int j : g.touched) {
        Update(layers[0].w.col(j), g.dw[0].col(j), mw_[0].col(j), vw_[0].col(j), b1, b2, step, eps,
               scale);
      }
    } else {
      Update(layers[l].w, g.dw[l], mw_[l], vw_[l], b1, b2, step, eps, scale);
    }
    Update(layers[l].b, g.db[l], mb_[l], vb_[l], b1, b2, step, eps, scale);
  }
}

namespace {

void PutMatrix(const MlpMatrix& m, ByteWriter* w) {
  w->Put<int64_t>(m.rows());
  w->Put<int64_t>(m.cols());
  w->PutArray(m.data(), m.size());
}

void GetMatrix(ByteReader* r, MlpMatrix* m) {
  const int64_t rows = r->Get<int64_t>();
  const int64_t cols = r->Get<int64_t>();
  if (rows != m->rows() || cols != m->cols()) r->Fail("Adam moment shape mismatch");
  r->GetArray(m->data(), m->size());
}

void PutVector(const MlpVector& v, ByteWriter* w) {
  w->Put<int64_t>(v.size());
  w->PutArray(v.data(), v.size());
}

void GetVector(ByteReader* r, MlpVector* v) {
  if (r->Get<int64_t>() != v->size()) r->Fail("Adam moment size mismatch");
  r->GetArray(v->data(), v->size());
}

}  // namespace

void Adam::Save(ByteWriter* w) const {
  w->Put<int64_t>(t_);
  w->Put<uint32_t>(mw_.size());
  for (size_t l = 0; l < mw_.size(); ++l) {
    PutMatrix(mw_[l], w);
    PutMatrix(vw_[l], w);
    PutVector(mb_[l], w);
    PutVector(vb_[l], w);
  }
}

void Adam::Load(ByteReader* r) {
  t_ = r->Get<int64_t>();
  if (r->Get<uint32_t>() != mw_.size()) r->Fail("Adam layer count mismatch");
  for (size_t l = 0; l < mw_.size(); ++l) {
    GetMatrix(r, &mw_[l]);
    GetMatrix(r, &vw_[l]);
    GetVector(r, &mb_[l]);
    GetVector(r, &vb_[l]);
  }
}

}  // namespace skylane
