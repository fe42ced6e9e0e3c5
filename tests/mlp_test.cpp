// Tests of the MLP (gradients vs finite differences, sparse path = dense path), Adam and the
// replay memory.
#include "common/learn/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "common/core/rng.h"
#include "common/learn/adam.h"
#include "common/learn/byte_io.h"
#include "common/learn/replay_memory.h"

namespace skylane {
namespace {

// A random sparse batch with a few non-zeros per sample (some columns repeated across samples).
SparseBatch RandomSparse(int dim, int batch, int nnz, uint64_t seed) {
  Rng rng(seed);
  SparseBatch b;
  b.Clear(dim);
  for (int s = 0; s < batch; ++s) {
    for (int k = 0; k < nnz; ++k) {
      b.Add(static_cast<int>(rng.Uniform(dim)), static_cast<float>(rng.UniformReal() * 2 - 1));
    }
    b.EndRow();
  }
  return b;
}

MlpMatrix RandomMatrix(int rows, int cols, uint64_t seed) {
  Rng rng(seed);
  MlpMatrix m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = static_cast<float>(rng.UniformReal() * 2 - 1);
  return m;
}

// loss = sum(c .* net(x)), so d loss / d out = c.
double Loss(const Mlp& net, const MlpMatrix& x, const MlpMatrix& c) {
  return static_cast<double>((net.Forward(x).array() * c.array()).sum());
}

TEST(MlpTest, GradientMatchesFiniteDifferences) {
  Mlp net({6, 5, 4, 3}, 7);
  // Non-zero biases so that the check covers them and moves units away from the ReLU kink.
  for (auto& l : net.layers()) l.b = RandomMatrix(static_cast<int>(l.b.size()), 1, 3) * 0.3f;
  const MlpMatrix x = RandomMatrix(6, 4, 11) * 2.0f;
  const MlpMatrix c = RandomMatrix(3, 4, 13);
  Mlp::Cache cache;
  net.Forward(x, &cache);
  MlpGradients g = net.MakeGradients();
  net.Backward(x, cache, c, &g);

  const float h = 1e-2f;
  int checked = 0;
  for (int l = 0; l < net.num_layers(); ++l) {
    auto check = [&](float* p, float analytic, const char* what, int i) {
      const float saved = *p;
      *p = saved + h;
      const double up = Loss(net, x, c);
      *p = saved - h;
      const double down = Loss(net, x, c);
      *p = saved;
      const double numeric = (up - down) / (2 * h);
      EXPECT_NEAR(analytic, numeric, 2e-3 + 1e-2 * std::abs(numeric))
          << "layer " << l << " " << what << " " << i;
      ++checked;
    };
    auto& layer = net.layers()[l];
    for (int i = 0; i < layer.w.size(); ++i) check(layer.w.data() + i, g.dw[l].data()[i], "w", i);
    for (int i = 0; i < layer.b.size(); ++i) check(layer.b.data() + i, g.db[l](i), "b", i);
  }
  EXPECT_EQ(checked, net.NumParameters());
}

TEST(MlpTest, SparseForwardEqualsDense) {
  Mlp net({50, 8, 6}, 3);
  const SparseBatch xs = RandomSparse(50, 9, 5, 21);
  const MlpMatrix xd = xs.ToDense();
  const MlpMatrix dense = net.Forward(xd);
  const MlpMatrix sparse = net.Forward(xs);
  ASSERT_EQ(dense.rows(), 6);
  ASSERT_EQ(dense.cols(), 9);
  EXPECT_TRUE(dense.isApprox(sparse, 1e-5f)) << dense << "\n---\n" << sparse;
  // ForwardHidden + OutputAt gives the same outputs.
  Mlp::Cache cache;
  const MlpMatrix& h = net.ForwardHidden(xs, &cache);
  for (int s = 0; s < 9; ++s)
    for (int a = 0; a < 6; ++a) EXPECT_NEAR(net.OutputAt(h, s, a), dense(a, s), 1e-5f);
}

TEST(MlpTest, SparseBackwardEqualsDense) {
  Mlp net({40, 7, 5, 4}, 5);
  const SparseBatch xs = RandomSparse(40, 6, 4, 31);
  const MlpMatrix xd = xs.ToDense();
  const MlpMatrix c = RandomMatrix(4, 6, 17);

  Mlp::Cache cd, cs;
  net.Forward(xd, &cd);
  net.Forward(xs, &cs);
  MlpGradients gd = net.MakeGradients(), gs = net.MakeGradients();
  net.Backward(xd, cd, c, &gd);
  net.Backward(xs, cs, c, &gs);
  for (int l = 0; l < net.num_layers(); ++l) {
    EXPECT_TRUE(gd.dw[l].isApprox(gs.dw[l], 1e-5f)) << "layer " << l;
    EXPECT_TRUE(gd.db[l].isApprox(gs.db[l], 1e-5f)) << "layer " << l;
  }
  // Only columns with an input entry were touched, each listed once.
  std::vector<int> expected;
  for (int j : xs.index)
    if (std::find(expected.begin(), expected.end(), j) == expected.end()) expected.push_back(j);
  std::vector<int> touched = gs.touched;
  std::sort(expected.begin(), expected.end());
  std::sort(touched.begin(), touched.end());
  EXPECT_EQ(touched, expected);

  // The selected-output form (one d_out entry per sample) equals the dense form.
  SelectedOutputGrad sel;
  MlpMatrix onehot = MlpMatrix::Zero(4, 6);
  for (int s = 0; s < 6; ++s) {
    sel.row.push_back(s % 4);
    sel.value.push_back(0.5f + s);
    onehot(s % 4, s) = 0.5f + s;
  }
  MlpGradients g1 = net.MakeGradients(), g2 = net.MakeGradients();
  net.Backward(xd, cd, onehot, &g1);
  Mlp::Cache ch;
  net.ForwardHidden(xs, &ch);
  net.Backward(xs, ch, sel, &g2);
  for (int l = 0; l < net.num_layers(); ++l) {
    EXPECT_TRUE(g1.dw[l].isApprox(g2.dw[l], 1e-5f)) << "layer " << l;
    EXPECT_TRUE(g1.db[l].isApprox(g2.db[l], 1e-5f)) << "layer " << l;
  }
  // Zero() clears exactly what was written.
  g2.Zero();
  for (int l = 0; l < net.num_layers(); ++l) {
    EXPECT_TRUE(g2.dw[l].isZero(0));
    EXPECT_TRUE(g2.db[l].isZero(0));
  }
}

TEST(AdamTest, LazyStepEqualsDenseStepOnTouchedColumns) {
  Mlp a({30, 6, 3}, 9);
  Mlp b = a;
  Adam lazy(a, {.learning_rate = 1e-2, .lazy = true});
  Adam dense(b, {.learning_rate = 1e-2, .lazy = false});
  const SparseBatch xs = RandomSparse(30, 5, 3, 41);
  const MlpMatrix c = RandomMatrix(3, 5, 43);
  MlpGradients g = a.MakeGradients();
  Mlp::Cache cache;
  a.Forward(xs, &cache);
  a.Backward(xs, cache, c, &g);
  lazy.Step(g, &a);
  dense.Step(g, &b);
  // One step from zero moments: touched columns move identically, untouched ones do not move.
  EXPECT_TRUE(a.layers()[0].w.isApprox(b.layers()[0].w, 1e-6f));
  EXPECT_TRUE(a.layers()[1].w.isApprox(b.layers()[1].w, 1e-6f));
}

TEST(AdamTest, FitsASmallRegression) {
  // y = sum of the two active inputs; the net must fit it on a fixed batch.
  Mlp net({10, 16, 1}, 1);
  Adam adam(net, {.learning_rate = 1e-2});
  SparseBatch xs;
  xs.Clear(10);
  MlpMatrix y(1, 20);
  Rng rng(5);
  for (int s = 0; s < 20; ++s) {
    const int i = static_cast<int>(rng.Uniform(10)), j = static_cast<int>(rng.Uniform(10));
    xs.Add(i, 1.0f);
    xs.Add(j, 1.0f);
    xs.EndRow();
    y(0, s) = static_cast<float>(i + j) / 10.0f;
  }
  MlpGradients g = net.MakeGradients();
  double first = 0, last = 0;
  for (int it = 0; it < 2000; ++it) {
    Mlp::Cache cache;
    const MlpMatrix out = net.Forward(xs, &cache);
    const MlpMatrix d = (out - y) * (2.0f / 20);
    const double loss = (out - y).squaredNorm() / 20;
    if (it == 0) first = loss;
    last = loss;
    g.Zero();
    net.Backward(xs, cache, d, &g);
    adam.Step(g, &net);
  }
  EXPECT_LT(last, 1e-3);
  EXPECT_LT(last, first / 100);
}

TEST(ReplayMemoryTest, WrapsAroundAndRoundTrips) {
  ReplayMemory m(3);
  for (int i = 0; i < 5; ++i) {
    Transition t;
    t.state.Add(i, 1.0f);
    t.action = i;
    t.reward = -static_cast<float>(i);
    t.discount = i == 4 ? 0.0f : 0.9f;
    t.next.Add(i + 1, 0.5f);
    t.next_valid = {i, i + 1};
    m.Push(t);
  }
  ASSERT_EQ(m.size(), 3);
  std::vector<int> actions;
  for (int i = 0; i < 3; ++i) actions.push_back(m.at(i).action);
  std::sort(actions.begin(), actions.end());
  EXPECT_EQ(actions, (std::vector<int>{2, 3, 4}));
  const ReplayMemory copy = ReplayMemory::Deserialize(m.Serialize());
  ASSERT_EQ(copy.size(), 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(copy.at(i), m.at(i));
  std::string bad = m.Serialize();
  bad.resize(bad.size() - 3);
  EXPECT_THROW(ReplayMemory::Deserialize(bad), std::runtime_error);
  Rng rng(1);
  std::vector<int> idx;
  m.Sample(100, rng, &idx);
  for (int i : idx) {
    EXPECT_GE(i, 0);
    EXPECT_LT(i, 3);
  }
}

TEST(ReplayMemoryTest, APartlyFilledMemoryRoundTripsAndKeepsFilling) {
  ReplayMemory m(4);
  Transition t;
  t.state.Add(1, 1.0f);
  m.Push(t);
  ReplayMemory copy = ReplayMemory::Deserialize(m.Serialize(), 4);
  EXPECT_EQ(copy.capacity(), 4);
  ASSERT_EQ(copy.size(), 1);
  for (int i = 0; i < 5; ++i) copy.Push(t);
  EXPECT_EQ(copy.size(), 4);
  EXPECT_THROW(ReplayMemory::Deserialize(m.Serialize(), 5), std::runtime_error);
}

// Demonstrations carry their own valid actions (version 2); a memory without any is written as
// version 1, so a version-1 memory re-serialises to exactly the bytes it was read from.
TEST(ReplayMemoryTest, ValidActionsRoundTripAndVersionOneStaysVersionOne) {
  ReplayMemory m(4);
  Transition t;
  t.state.Add(1, 1.0f);
  t.next_valid = {0, 1};
  m.Push(t);
  const std::string v1 = m.Serialize();
  uint32_t version = 0;
  std::memcpy(&version, v1.data() + 4, 4);
  EXPECT_EQ(version, 1u);
  EXPECT_EQ(ReplayMemory::Deserialize(v1).Serialize(), v1);
  t.valid = {1, 2};
  m.Push(t);
  const std::string v2 = m.Serialize();
  std::memcpy(&version, v2.data() + 4, 4);
  EXPECT_EQ(version, 2u);
  const ReplayMemory back = ReplayMemory::Deserialize(v2);
  ASSERT_EQ(back.size(), 2);
  EXPECT_TRUE(back.at(0).valid.empty());
  EXPECT_EQ(back.at(1).valid, (std::vector<int>{1, 2}));
  EXPECT_EQ(back.Serialize(), v2);
}

TEST(ReplayMemoryTest, DeclaredSizesAreBoundedByTheBufferBeforeAllocating) {
  auto header = [](uint64_t capacity, uint64_t size, uint64_t next) {
    ByteWriter w;
    w.Put<uint32_t>(0x50455253);  // "SREP"
    w.Put<uint32_t>(1);
    w.Put<uint64_t>(capacity);
    w.Put<uint64_t>(size);
    w.Put<uint64_t>(next);
    return w.str();
  };
  auto error_of = [](const std::string& bytes) -> std::string {
    try {
      ReplayMemory::Deserialize(bytes);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  // 2^28 transitions declared in a 32-byte buffer: refused before anything is allocated.
  std::string err = error_of(header(1u << 28, 1u << 28, 0));
  EXPECT_NE(err.find("replay memory declares 268435456 entries"), std::string::npos) << err;
  err = error_of(header(1'000'000'000, 0, 0));
  EXPECT_NE(err.find("inconsistent sizes"), std::string::npos) << err;
  // One transition whose state declares 2^24 entries.
  std::string one = header(8, 1, 1);
  ByteWriter w;
  w.Put<uint32_t>(1u << 24);
  one += w.str() + std::string(32, '\0');  // room for one transition, not for 2^24 entries
  err = error_of(one);
  EXPECT_NE(err.find("sparse vector declares 16777216 entries"), std::string::npos) << err;
}

}  // namespace
}  // namespace skylane
