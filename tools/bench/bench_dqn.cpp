// skylane-bench-dqn: the skylane DQN update and forward pass at the paper's network sizes
// (near-grid9 and aoba43), to compare with tools/bench/dqn_torch.py (PyTorch, same sizes).
#include <benchmark/benchmark.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench_states.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/learn/dqn.h"
#include "common/learn/mlp.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane::bench {

const char* MapName(int64_t i) { return i == 0 ? "near-grid9" : "aoba43"; }

// Realistic τ samples of one map: search drones fly episodes and every active drone's input is
// encoded at every step (see bench_states.h). Cached per map.
const StateSet& States(int64_t map) {
  static std::unique_ptr<StateSet> cache[2];
  if (!cache[map]) cache[map] = std::make_unique<StateSet>(CollectStates(MapName(map), 4096));
  return *cache[map];
}

namespace {

enum Variant : int64_t {
  kExactAdam = 0,  // target net, no mask, exact Adam: the same arithmetic as the PyTorch side
  kLazyAdam = 1,   // the same, lazy Adam (only the touched first-layer columns step)
  kDefault = 2,    // DqnConfig::Default: lazy Adam, target net, action masking
  kPaper = 3,      // DqnConfig::Paper: no target net, no mask, (lazy) Adam
};

const char* VariantName(int64_t v) {
  switch (v) {
    case kExactAdam:
      return "exact-adam";
    case kLazyAdam:
      return "lazy-adam";
    case kDefault:
      return "default";
    default:
      return "paper";
  }
}

DqnConfig MakeConfig(int nodes, int64_t variant) {
  DqnConfig c = variant == kPaper ? DqnConfig::Paper(nodes) : DqnConfig::Default(nodes);
  c.batch_size = 64;
  c.learn_starts = 64;
  c.replay_capacity = 8192;
  c.seed = 3;
  if (variant == kExactAdam || variant == kLazyAdam) c.action_mask = false;
  c.adam.lazy = variant != kExactAdam;
  return c;
}

std::unique_ptr<Dqn> FilledDqn(const StateSet& set, int64_t variant) {
  auto dqn = std::make_unique<Dqn>(set.input_size, set.nodes, MakeConfig(set.nodes, variant));
  for (const Transition& t : set.transitions) dqn->Remember(t);
  for (int i = 0; i < 20; ++i) dqn->Update();  // warm-up: scratch buffers reach their size
  return dqn;
}

// One Dqn::Update(): sample 64 transitions from the replay memory, forward τ (online) and τ'
// (target), TD targets, backward through the selected outputs, Adam step.
void BM_DqnUpdate(benchmark::State& state) {
  const StateSet& set = States(state.range(0));
  auto dqn = FilledDqn(set, state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(dqn->Update());
  state.counters["updates/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["input"] = set.input_size;
  state.counters["nnz/state"] = set.mean_nnz;
  state.SetLabel(std::string(MapName(state.range(0))) + " " + VariantName(state.range(1)));
}
BENCHMARK(BM_DqnUpdate)
    ->ArgNames({"map", "variant"})
    ->ArgsProduct({{0, 1}, {kExactAdam, kLazyAdam, kDefault, kPaper}});

// One greedy forward pass of one state (what an acting drone does every step): Q(τ) then
// argmax over all outputs.
void BM_DqnForward(benchmark::State& state) {
  const StateSet& set = States(state.range(0));
  auto dqn = FilledDqn(set, kExactAdam);
  size_t k = 0;
  const std::vector<int> all;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dqn->Greedy(set.transitions[k].state, all));
    if (++k == set.transitions.size()) k = 0;
  }
  state.counters["forwards/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(MapName(state.range(0)));
}
BENCHMARK(BM_DqnForward)->ArgName("map")->Arg(0)->Arg(1);

// The dense reference path of the same update (Mlp::Forward/Backward on dense matrices, exact
// Adam): what the work costs without exploiting τ's sparsity (Eigen GEMM instead of OpenBLAS).
void BM_DenseUpdate(benchmark::State& state) {
  const StateSet& set = States(state.range(0));
  const int batch = 64;
  DqnConfig config = MakeConfig(set.nodes, kExactAdam);
  Mlp net({set.input_size, set.nodes, set.nodes}, 5);
  Mlp target = net;
  Adam adam(net, config.adam);
  MlpGradients g = net.MakeGradients();
  const int pool = 16;
  std::vector<MlpMatrix> xs, xs_next;
  std::vector<std::vector<int>> acts;
  std::vector<std::vector<float>> rews, discs;
  for (int p = 0; p < pool; ++p) {
    SparseBatch sb, sn;
    sb.Clear(set.input_size);
    sn.Clear(set.input_size);
    acts.emplace_back();
    rews.emplace_back();
    discs.emplace_back();
    for (int s = 0; s < batch; ++s) {
      const Transition& t = set.transitions[(p * batch + s * 7) % set.transitions.size()];
      AppendRow(t.state, &sb);
      AppendRow(t.next, &sn);
      acts.back().push_back(t.action);
      rews.back().push_back(t.reward);
      discs.back().push_back(t.discount);
    }
    xs.push_back(sb.ToDense());
    xs_next.push_back(sn.ToDense());
  }
  Mlp::Cache cache;
  MlpMatrix d_out(set.nodes, batch);
  int k = 0;
  for (auto _ : state) {
    const MlpMatrix q = net.Forward(xs[k], &cache);
    const MlpMatrix q_next = target.Forward(xs_next[k]);
    d_out.setZero();
    for (int s = 0; s < batch; ++s) {
      const double y = rews[k][s] + discs[k][s] * q_next.col(s).maxCoeff();
      d_out(acts[k][s], s) = static_cast<MlpScalar>(2.0 * (q(acts[k][s], s) - y) / batch);
    }
    g.Zero();
    net.Backward(xs[k], cache, d_out, &g);
    adam.Step(g, &net);
    k = (k + 1) % pool;
  }
  state.counters["updates/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(MapName(state.range(0))) + " dense");
}
BENCHMARK(BM_DenseUpdate)->ArgName("map")->Arg(0)->Arg(1);

}  // namespace
}  // namespace skylane::bench

// `--dump_states=DIR` writes the τ transitions of both maps as DIR/MAP.states.json (read by
// dqn_torch.py so that PyTorch trains on the very same inputs) and exits; otherwise the usual
// Google Benchmark command line.
int main(int argc, char** argv) {
  const std::string flag = "--dump_states=";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind(flag, 0) != 0) continue;
    const std::string dir = arg.substr(flag.size());
    for (int64_t m : {0, 1}) {
      const skylane::bench::StateSet& set = skylane::bench::States(m);
      nlohmann::json j = {{"map", set.map},
                          {"nodes", set.nodes},
                          {"input", set.input_size},
                          {"mean_nnz", set.mean_nnz}};
      nlohmann::json rows = nlohmann::json::array();
      for (const skylane::Transition& t : set.transitions) {
        rows.push_back({{"si", t.state.index},
                        {"sv", t.state.value},
                        {"a", t.action},
                        {"r", t.reward},
                        {"d", t.discount},
                        {"ni", t.next.index},
                        {"nv", t.next.value}});
      }
      j["transitions"] = rows;
      const std::string path = dir + "/" + set.map + ".states.json";
      std::ofstream out(path);
      out << j.dump() << "\n";
      if (!out) {
        std::cerr << "cannot write " << path << "\n";
        return 1;
      }
      std::cout << "wrote " << path << " (" << set.transitions.size() << " transitions)\n";
    }
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
