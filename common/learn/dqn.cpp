#include "common/learn/dqn.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/learn/byte_io.h"

namespace skylane {

double EpsilonSchedule::At(int64_t t) const {
  if (decay_steps <= 0 || t >= decay_steps) return end;
  const double f = static_cast<double>(std::max<int64_t>(t, 0)) / static_cast<double>(decay_steps);
  return start + (end - start) * f;
}

DqnConfig DqnConfig::Paper(int num_nodes) {
  DqnConfig c;
  c.hidden = {num_nodes};
  c.gamma = 0.9;
  c.target_network = false;
  c.double_dqn = false;
  c.action_mask = false;
  return c;
}

DqnConfig DqnConfig::Default(int num_nodes) {
  DqnConfig c;
  c.hidden = {num_nodes};
  c.gamma = 0.9;
  c.target_network = true;
  c.double_dqn = false;
  c.action_mask = true;
  return c;
}

namespace {

constexpr char kMagic[8] = {'S', 'K', 'Y', 'D', 'Q', 'N', '0', '1'};
constexpr int64_t kMaxNetworkParameters = int64_t{1} << 28;

std::vector<int> LayerSizes(int input_size, const std::vector<int>& hidden, int num_actions) {
  std::vector<int> sizes = {input_size};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(num_actions);
  return sizes;
}

void PutNet(const Mlp& net, ByteWriter* w) {
  w->Put<uint32_t>(net.sizes().size());
  for (int s : net.sizes()) w->Put<int32_t>(s);
  for (const auto& l : net.layers()) {
    w->PutArray(l.w.data(), l.w.size());
    w->PutArray(l.b.data(), l.b.size());
  }
}

Mlp GetNet(ByteReader* r) {
  const uint32_t n = r->Get<uint32_t>();
  if (n < 2 || n > 64) r->Fail("bad layer count " + std::to_string(n));
  std::vector<int> sizes(n);
  int64_t params = 0;
  for (uint32_t i = 0; i < n; ++i) {
    sizes[i] = r->Get<int32_t>();
    if (sizes[i] <= 0 || sizes[i] > (1 << 22))
      r->Fail("bad layer size " + std::to_string(sizes[i]));
    if (i > 0) params += static_cast<int64_t>(sizes[i - 1]) * sizes[i];
  }
  if (params > kMaxNetworkParameters) {
    r->Fail("implausible parameter count " + std::to_string(params) + " (limit " +
            std::to_string(kMaxNetworkParameters) + ")");
  }
  // Weights and biases are float32: the input must hold them all before anything is allocated.
  int64_t biases = 0;
  for (uint32_t i = 1; i < n; ++i) biases += sizes[i];
  r->NeedCount(static_cast<uint64_t>(params + biases), sizeof(MlpScalar), "network");
  Mlp net(sizes, 0);
  for (auto& l : net.layers()) {
    r->GetArray(l.w.data(), l.w.size());
    r->GetArray(l.b.data(), l.b.size());
  }
  return net;
}

}  // namespace

std::string SerializeNetwork(const Mlp& net, const std::string& metadata_json) {
  ByteWriter w;
  w.PutArray(kMagic, 8);
  w.Put<uint32_t>(kDqnWeightsVersion);
  w.PutBytes(metadata_json);
  PutNet(net, &w);
  const uint64_t sum = Fnv1a(w.str().data(), w.str().size());
  w.Put<uint64_t>(sum);
  return w.str();
}

Mlp DeserializeNetwork(const std::string& bytes, std::string* metadata_json,
                       const std::string& what) {
  ByteReader r(bytes, what);
  char magic[8];
  r.GetArray(magic, 8);
  if (!std::equal(magic, magic + 8, kMagic)) r.Fail("not a skylane DQN weights file (bad magic)");
  const uint32_t version = r.Get<uint32_t>();
  if (version == 1) {
    r.Fail(
        "weights format version 1 is no longer read: its checksum was not FNV-1a (a wrong "
        "offset basis); this build reads version " +
        std::to_string(kDqnWeightsVersion) + ", retrain to get a version-" +
        std::to_string(kDqnWeightsVersion) + " file");
  }
  if (version != kDqnWeightsVersion) {
    r.Fail("unsupported weights version " + std::to_string(version) + " (this build reads " +
           std::to_string(kDqnWeightsVersion) + ")");
  }
  std::string meta = r.GetBytes();
  Mlp net = GetNet(&r);
  const size_t body = r.pos();
  const uint64_t sum = r.Get<uint64_t>();
  if (sum != Fnv1a(bytes.data(), body)) r.Fail("checksum mismatch (corrupted weights)");
  if (!r.AtEnd()) r.Fail("trailing bytes after the checksum");
  if (metadata_json) *metadata_json = std::move(meta);
  return net;
}

void AddSkip(const SparseVector& v, double input_skip, int offset, std::vector<MlpScalar>* q) {
  if (input_skip == 0.0) return;
  const int n = static_cast<int>(q->size());
  for (int k = 0; k < v.nnz(); ++k) {
    const int a = static_cast<int>(v.index[k]) - offset;
    if (a >= 0 && a < n) (*q)[a] += static_cast<MlpScalar>(input_skip) * v.value[k];
  }
}

int ArgmaxQ(std::span<const MlpScalar> q, std::span<const int> valid) {
  int best = -1;
  MlpScalar best_q = -std::numeric_limits<MlpScalar>::infinity();
  if (valid.empty()) {
    for (int a = 0; a < static_cast<int>(q.size()); ++a) {
      if (best < 0 || q[a] > best_q) best = a, best_q = q[a];
    }
  } else {
    for (int a : valid) {
      if (best < 0 || q[a] > best_q || (q[a] == best_q && a < best)) best = a, best_q = q[a];
    }
  }
  return best;
}

Dqn::Dqn(int input_size, int num_actions, DqnConfig config)
    : config_(std::move(config)),
      net_(LayerSizes(input_size, config_.hidden, num_actions), config_.seed),
      target_(net_),
      adam_(net_, config_.adam),
      memory_(config_.replay_capacity),
      demos_(config_.demo_capacity),
      priorities_(config_.prioritized ? config_.replay_capacity : 1),
      rng_(MixSeed(config_.seed, 0x64716e)),
      grads_(net_.MakeGradients()) {
  if (config_.hidden.empty()) throw std::invalid_argument("Dqn: at least one hidden layer");
  if (config_.batch_size <= 0) throw std::invalid_argument("Dqn: batch_size must be > 0");
  if (config_.prioritized && (!(config_.priority_alpha >= 0) || !(config_.priority_beta >= 0) ||
                              config_.priority_beta > 1 || !(config_.priority_eps > 0))) {
    throw std::invalid_argument(
        "Dqn: prioritised replay needs alpha >= 0, beta in [0, 1] and eps > 0 (got alpha " +
        std::to_string(config_.priority_alpha) + ", beta " + std::to_string(config_.priority_beta) +
        ", eps " + std::to_string(config_.priority_eps) + ")");
  }
  if (config_.output_init_scale != 1.0) {
    net_.layers().back().w *= static_cast<MlpScalar>(config_.output_init_scale);
    target_ = net_;
  }
}

void Dqn::QValues(const SparseVector& state, std::vector<MlpScalar>* q) const {
  SparseBatch b;
  b.Clear(net_.input_size());
  AppendRow(state, &b);
  const MlpMatrix out = net_.Forward(b);
  q->assign(out.data(), out.data() + out.size());
  AddSkip(state, config_.input_skip, config_.skip_offset, q);
}

int Dqn::Greedy(const SparseVector& state, std::span<const int> valid) const {
  std::vector<MlpScalar> q;
  QValues(state, &q);
  return ArgmaxQ(q, config_.action_mask ? valid : std::span<const int>());
}

int Dqn::Act(const SparseVector& state, std::span<const int> valid, double epsilon,
             Rng& rng) const {
  if (rng.UniformReal() < epsilon) {
    if (config_.action_mask && !valid.empty()) return valid[rng.Uniform(valid.size())];
    return static_cast<int>(rng.Uniform(num_actions()));
  }
  return Greedy(state, valid);
}

void Dqn::Remember(const Transition& t) {
  const int slot = memory_.Push(t);
  if (config_.prioritized) {
    priorities_.Set(slot, std::pow(max_priority_, config_.priority_alpha));
  }
}

void Dqn::ClearMemory() {
  memory_.Clear();
  if (config_.prioritized) priorities_.Clear();
}

double Dqn::Beta() const {
  if (!config_.prioritized) return 0.0;
  if (config_.priority_beta_updates <= 0) return 1.0;
  const double f = std::min(
      1.0, static_cast<double>(updates_) / static_cast<double>(config_.priority_beta_updates));
  return config_.priority_beta + (1.0 - config_.priority_beta) * f;
}

void Dqn::RememberDemo(const Transition& t) {
  const int a_e = t.margin_action();
  if (std::find(t.valid.begin(), t.valid.end(), a_e) == t.valid.end()) {
    throw std::invalid_argument("Dqn::RememberDemo: the teacher's action " + std::to_string(a_e) +
                                " is not among the allowed actions");
  }
  demos_.Push(t);
}

double Dqn::Update() {
  const bool with_demos = demos_.size() > 0 && config_.demo_fraction > 0;
  const int available = memory_.size() + (with_demos ? demos_.size() : 0);
  if (available < std::max(config_.learn_starts, 1)) return -1.0;
  const int batch = config_.batch_size;
  int n_demo = 0;
  if (with_demos) {
    n_demo =
        memory_.size() == 0
            ? batch
            : std::clamp(static_cast<int>(std::lround(batch * config_.demo_fraction)), 1, batch);
  }
  const int n_agent = batch - n_demo;
  sample_.clear();
  demo_sample_.clear();
  weights_.assign(n_agent, 1.0);
  if (n_agent > 0 && config_.prioritized) {
    // Stratified proportional draws: one uniform point in each of n_agent equal slices.
    const double total = priorities_.Total();
    const double slice = total / n_agent;
    const double beta = Beta();
    const double n_mem = static_cast<double>(memory_.size());
    sample_.resize(n_agent);
    double w_max = 0.0;
    for (int j = 0; j < n_agent; ++j) {
      const int i = priorities_.Find((j + rng_.UniformReal()) * slice);
      sample_[j] = i;
      weights_[j] = std::pow(n_mem * priorities_.Get(i) / total, -beta);
      w_max = std::max(w_max, weights_[j]);
    }
    for (double& w : weights_) w /= w_max;
  } else if (n_agent > 0) {
    memory_.Sample(n_agent, rng_, &sample_);
  }
  if (n_demo > 0) demos_.Sample(n_demo, rng_, &demo_sample_);
  batch_.clear();
  for (int i : sample_) batch_.push_back(&memory_.at(i));
  for (int i : demo_sample_) batch_.push_back(&demos_.at(i));
  states_.Clear(net_.input_size());
  nexts_.Clear(net_.input_size());
  for (const Transition* t : batch_) {
    AppendRow(t->state, &states_);
    AppendRow(t->next, &nexts_);
  }
  const Mlp& target = target_net();
  const MlpMatrix& h = net_.ForwardHidden(states_, &cache_);
  const MlpMatrix& h_next = target.ForwardHidden(nexts_, &cache_next_);
  const MlpMatrix* h_online_next = nullptr;
  if (config_.double_dqn) h_online_next = &net_.ForwardHidden(nexts_, &cache_next_online_);
  const bool full_next = !config_.action_mask;
  const MlpScalar skip = static_cast<MlpScalar>(config_.input_skip);
  const int off = config_.skip_offset;
  const MlpScalar q_skip = config_.skip_in_q ? skip : MlpScalar(0);  // the skip's part of Q
  if (full_next) {
    // Every action is a candidate: one small GEMM beats per-action dot products.
    const MlpLayer& out = target.layers().back();
    q_next_.noalias() = out.w * h_next;
    q_next_.colwise() += out.b;
  }
  MlpMatrix q_online_next;
  if (full_next && config_.double_dqn) {
    const MlpLayer& out = net_.layers().back();
    q_online_next.noalias() = out.w * *h_online_next;
    q_online_next.colwise() += out.b;
  }
  MlpMatrix q_next_raw;
  if (full_next && skip != 0 && !config_.skip_in_q) q_next_raw = q_next_;
  if (full_next && skip != 0) {
    for (int s = 0; s < batch; ++s) {
      const SparseVector& nx = batch_[s]->next;
      for (int k = 0; k < nx.nnz(); ++k) {
        const int a = static_cast<int>(nx.index[k]) - off;
        if (a < 0 || a >= num_actions()) continue;
        q_next_(a, s) += skip * nx.value[k];
        if (config_.double_dqn) q_online_next(a, s) += skip * nx.value[k];
      }
    }
  }

  // Output rows as contiguous columns: Q(·, a) = wt.col(a) · h + b(a).
  wt_online_ = net_.layers().back().w.transpose();
  if (config_.target_network) wt_target_ = target.layers().back().w.transpose();
  const MlpMatrix& wt_target = config_.target_network ? wt_target_ : wt_online_;
  const MlpVector& b_online = net_.layers().back().b;
  const MlpVector& b_target = target.layers().back().b;
  auto out_at = [](const MlpMatrix& wt, const MlpVector& b, const MlpMatrix& hh, int s, int a) {
    return wt.col(a).dot(hh.col(s)) + b(a);
  };

  d_out_.row.resize(batch);
  d_out_.value.resize(batch);
  if (n_demo > 0) d_full_.setZero(num_actions(), batch);
  double loss = 0.0, margin_loss = 0.0;
  const MlpScalar scale = MlpScalar(2) / static_cast<MlpScalar>(batch);
  const MlpScalar margin_scale = static_cast<MlpScalar>(config_.demo_weight) / batch;
  for (int s = 0; s < batch; ++s) {
    const Transition& t = *batch_[s];
    double y = t.reward;
    if (t.discount != 0.0f) {
      double next_value = 0.0;
      if (full_next) {
        int a_star;
        if (config_.double_dqn) {
          q_online_next.col(s).maxCoeff(&a_star);
        } else {
          q_next_.col(s).maxCoeff(&a_star);
        }
        next_value = q_next_raw.size() ? q_next_raw(a_star, s) : q_next_(a_star, s);
      } else if (!t.next_valid.empty()) {
        int a_star = -1;
        MlpScalar best = 0;
        const MlpMatrix& hs = config_.double_dqn ? *h_online_next : h_next;
        const MlpMatrix& wt = config_.double_dqn ? wt_online_ : wt_target;
        const MlpVector& bb = config_.double_dqn ? b_online : b_target;
        for (int a : t.next_valid) {
          const MlpScalar v = out_at(wt, bb, hs, s, a) + skip * SkipInput(t.next, off, a);
          if (a_star < 0 || v > best) a_star = a, best = v;
        }
        next_value = out_at(wt_target, b_target, h_next, s, a_star) +
                     q_skip * SkipInput(t.next, off, a_star);
      }
      y += t.discount * next_value;
    }
    const MlpScalar q =
        out_at(wt_online_, b_online, h, s, t.action) + q_skip * SkipInput(t.state, off, t.action);
    const double td = q - y;
    loss += td * td;
    // Prioritised replay: the sample's importance-sampling weight scales its TD gradient, and
    // its new priority is its TD error now.
    const MlpScalar w = s < n_agent ? static_cast<MlpScalar>(weights_[s]) : MlpScalar(1);
    if (config_.prioritized && s < n_agent) {
      const double p = std::abs(td) + config_.priority_eps;
      max_priority_ = std::max(max_priority_, p);
      priorities_.Set(sample_[s], std::pow(p, config_.priority_alpha));
    }
    d_out_.row[s] = t.action;
    d_out_.value[s] = scale * w * static_cast<MlpScalar>(td);
    if (n_demo == 0) continue;
    d_full_(t.action, s) += scale * w * static_cast<MlpScalar>(td);
    if (s < n_agent) continue;
    // Large margin on the acting score S(τ, a) = MLP(τ)_a + skip·τ[offset + a].
    const auto score = [&](int a) {
      return out_at(wt_online_, b_online, h, s, a) + skip * SkipInput(t.state, off, a);
    };
    const int a_e = t.margin_action();  // the teacher's action (a DAgger label or the one taken)
    const MlpScalar expert = score(a_e);
    int a_max = a_e;
    MlpScalar best = expert;
    for (int a : t.valid) {
      if (a == a_e) continue;
      const MlpScalar v = score(a) + static_cast<MlpScalar>(config_.margin);
      if (v > best) a_max = a, best = v;
    }
    if (a_max != a_e) {
      margin_loss += best - expert;
      d_full_(a_max, s) += margin_scale;
      d_full_(a_e, s) -= margin_scale;
    }
  }
  grads_.Zero();
  if (n_demo > 0) {
    net_.Backward(states_, cache_, d_full_, &grads_);
  } else {
    net_.Backward(states_, cache_, d_out_, &grads_);
  }
  adam_.Step(grads_, &net_);
  ++updates_;
  last_margin_loss_ = n_demo > 0 ? margin_loss / n_demo : 0.0;
  if (config_.target_network && config_.target_sync > 0 && updates_ % config_.target_sync == 0) {
    SyncTarget();
  }
  return loss / batch;
}

namespace {
constexpr uint32_t kStateMagic = 0x54535153;  // "SQST"
// Version 2 adds the demonstration memory after the replay memory; version 3 (written only with
// prioritised replay) adds the largest priority and each memory slot's priority after it.
// Versions 1 and 2 are still read.
constexpr uint32_t kStateVersion = 2;
constexpr uint32_t kPrioritizedStateVersion = 3;
}  // namespace

std::string Dqn::SerializeState() const {
  ByteWriter w;
  w.Put(kStateMagic);
  w.Put(config_.prioritized ? kPrioritizedStateVersion : kStateVersion);
  PutNet(net_, &w);
  PutNet(target_, &w);
  adam_.Save(&w);
  w.Put<int64_t>(updates_);
  static_assert(std::is_trivially_copyable_v<Rng>);
  w.Put(rng_);
  w.PutBytes(memory_.Serialize());
  w.PutBytes(demos_.Serialize());
  if (config_.prioritized) {
    w.Put<double>(max_priority_);
    std::vector<double> p(memory_.size());
    for (int i = 0; i < memory_.size(); ++i) p[i] = priorities_.Get(i);
    w.Put<uint32_t>(p.size());
    w.PutArray(p.data(), p.size());
  }
  return w.str();
}

void Dqn::RestoreState(const std::string& bytes) {
  ByteReader r(bytes, "DQN state");
  if (r.Get<uint32_t>() != kStateMagic) r.Fail("bad magic");
  const uint32_t version = r.Get<uint32_t>();
  if (version < 1 || version > kPrioritizedStateVersion) r.Fail("unsupported version");
  if ((version == kPrioritizedStateVersion) != config_.prioritized) {
    r.Fail(config_.prioritized
               ? "state has no replay priorities (written without prioritised replay)"
               : "state has replay priorities (written with prioritised replay)");
  }
  Mlp net = GetNet(&r);
  Mlp target = GetNet(&r);
  if (net.sizes() != net_.sizes() || target.sizes() != net_.sizes()) {
    r.Fail("network sizes differ from this learner's configuration");
  }
  net_ = std::move(net);
  target_ = std::move(target);
  adam_.Load(&r);
  updates_ = r.Get<int64_t>();
  rng_ = r.Get<Rng>();
  ReplayMemory memory = ReplayMemory::Deserialize(r.GetBytes(), config_.replay_capacity);
  ReplayMemory demos(config_.demo_capacity);
  if (version >= 2) demos = ReplayMemory::Deserialize(r.GetBytes(), config_.demo_capacity);
  double max_priority = 1.0;
  std::vector<double> priorities;
  if (version == kPrioritizedStateVersion) {
    max_priority = r.Get<double>();
    const uint32_t n = r.Get<uint32_t>();
    if (n != static_cast<uint32_t>(memory.size())) {
      r.Fail("priority count " + std::to_string(n) + " differs from the memory's " +
             std::to_string(memory.size()) + " transitions");
    }
    r.NeedCount(n, sizeof(double), "priorities");
    priorities.resize(n);
    r.GetArray(priorities.data(), n);
    for (double p : priorities) {
      if (!(p >= 0) || !std::isfinite(p)) r.Fail("bad replay priority " + std::to_string(p));
    }
    if (!(max_priority > 0) || !std::isfinite(max_priority)) r.Fail("bad largest priority");
  }
  if (!r.AtEnd()) r.Fail("trailing bytes");
  // Every index must fit this network before a kernel reads through it.
  const auto inputs_fit = [&](const SparseVector& v) {
    for (const uint32_t i : v.index) {
      if (i >= static_cast<uint32_t>(input_size())) return false;
    }
    return true;
  };
  for (const ReplayMemory* m : {&memory, &demos}) {
    for (int i = 0; i < m->size(); ++i) {
      const Transition& t = m->at(i);
      bool ok =
          t.action >= 0 && t.action < num_actions() && inputs_fit(t.state) && inputs_fit(t.next);
      for (int a : t.next_valid) ok = ok && a >= 0 && a < num_actions();
      for (int a : t.valid) ok = ok && a >= 0 && a < num_actions();
      if (!ok) {
        r.Fail(std::string(m == &demos ? "demonstration " : "replay transition ") +
               std::to_string(i) + " does not fit the network");
      }
    }
  }
  memory_ = std::move(memory);
  demos_ = std::move(demos);
  if (config_.prioritized) {
    priorities_.Clear();
    for (size_t i = 0; i < priorities.size(); ++i)
      priorities_.Set(static_cast<int>(i), priorities[i]);
    max_priority_ = max_priority;
  }
  grads_ = net_.MakeGradients();
}

}  // namespace skylane
