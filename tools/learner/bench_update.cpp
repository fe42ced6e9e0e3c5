// skylane-learner-bench: times one DQN minibatch update and one forward pass at the paper's aoba43
// sizes (input 5|V|+|V|^2 = 2064, hidden 43, output 43, batch 64), sparse and dense paths.
#include <benchmark/benchmark.h>

#include "common/core/rng.h"
#include "common/learn/dqn.h"

namespace skylane {
namespace {

constexpr int kNodes = 43;
constexpr int kInput = 5 * kNodes + kNodes * kNodes;

// A τ shaped like the encoder's: ~5 coll entries, 2 one-hots, 3 task cells, ~6 position entries.
SparseVector FakeTau(Rng& rng) {
  SparseVector v;
  std::vector<std::pair<int, float>> e;
  for (int k = 0; k < 5; ++k) e.push_back({static_cast<int>(rng.Uniform(kNodes)), 0.9f});
  e.push_back({kNodes + static_cast<int>(rng.Uniform(kNodes)), 1.0f});
  e.push_back({2 * kNodes + static_cast<int>(rng.Uniform(kNodes)), 1.0f});
  for (int k = 0; k < 3; ++k)
    e.push_back({3 * kNodes + static_cast<int>(rng.Uniform(kNodes * kNodes)), 1.0f});
  for (int k = 0; k < 6; ++k)
    e.push_back({3 * kNodes + kNodes * kNodes + static_cast<int>(rng.Uniform(2 * kNodes)), 0.5f});
  std::sort(e.begin(), e.end());
  for (auto [i, x] : e) v.Add(i, x);
  return v;
}

Dqn MakeFilled(bool mask, bool target, bool double_dqn) {
  DqnConfig c = DqnConfig::Default(kNodes);
  c.action_mask = mask;
  c.target_network = target;
  c.double_dqn = double_dqn;
  c.learn_starts = 1;
  c.input_skip = 1.0;
  Dqn dqn(kInput, kNodes, c);
  Rng rng(3);
  for (int i = 0; i < 5000; ++i) {
    Transition t;
    t.state = FakeTau(rng);
    t.action = static_cast<int>(rng.Uniform(kNodes));
    t.reward = -0.3f;
    t.discount = 0.9f;
    t.next = FakeTau(rng);
    for (int k = 0; k < 5; ++k) t.next_valid.push_back(static_cast<int>(rng.Uniform(kNodes)));
    dqn.Remember(t);
  }
  return dqn;
}

void BM_DqnUpdate(benchmark::State& state) {
  Dqn dqn = MakeFilled(state.range(0) != 0, true, state.range(1) != 0);
  for (auto _ : state) benchmark::DoNotOptimize(dqn.Update());
  state.SetLabel(std::string(state.range(0) ? "masked" : "all-actions") +
                 (state.range(1) ? ",double" : ""));
}
BENCHMARK(BM_DqnUpdate)
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Args({0, 1})
    ->Unit(benchmark::kMicrosecond);

void BM_DqnUpdatePaper(benchmark::State& state) {
  Dqn dqn = MakeFilled(false, false, false);
  for (auto _ : state) benchmark::DoNotOptimize(dqn.Update());
}
BENCHMARK(BM_DqnUpdatePaper)->Unit(benchmark::kMicrosecond);

// The dense reference update path: dense forward/backward of a 64-batch and exact (non-lazy)
// Adam over every parameter, for comparison.
void BM_DenseReferenceUpdate(benchmark::State& state) {
  Mlp net({kInput, kNodes, kNodes}, 1);
  Adam adam(net, {.lazy = false});
  Rng rng(5);
  SparseBatch b;
  b.Clear(kInput);
  for (int s = 0; s < 64; ++s) AppendRow(FakeTau(rng), &b);
  const MlpMatrix x = b.ToDense();
  MlpGradients g = net.MakeGradients();
  for (auto _ : state) {
    Mlp::Cache cache;
    const MlpMatrix q = net.Forward(x, &cache);
    const MlpMatrix q2 = net.Forward(x);  // the bootstrap pass on τ'
    MlpMatrix d = MlpMatrix::Zero(q.rows(), q.cols());
    for (int s = 0; s < 64; ++s) d(s % kNodes, s) = q(s % kNodes, s) - q2.col(s).maxCoeff();
    g.Zero();
    net.Backward(x, cache, d, &g);
    adam.Step(g, &net);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_DenseReferenceUpdate)->Unit(benchmark::kMicrosecond);

void BM_ForwardOne(benchmark::State& state) {
  Dqn dqn = MakeFilled(true, true, false);
  Rng rng(9);
  const SparseVector tau = FakeTau(rng);
  std::vector<MlpScalar> q;
  for (auto _ : state) {
    dqn.QValues(tau, &q);
    benchmark::DoNotOptimize(q.data());
  }
}
BENCHMARK(BM_ForwardOne)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace skylane

BENCHMARK_MAIN();
