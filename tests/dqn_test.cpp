// Tests of the DQN: it learns a tiny deterministic chain to its optimum; weights round-trip.
#include "common/learn/dqn.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/learn/byte_io.h"

namespace skylane {
namespace {

// A chain 0 - 1 - ... - (n-1): action 0 moves left (or stays at 0), action 1 moves right; each
// step costs -1; reaching n-1 ends the episode. Optimal: always right, Q*(s, right) =
// -(1 - γ^(n-1-s)) / (1 - γ).
constexpr int kChain = 6;

SparseVector OneHot(int s) {
  SparseVector v;
  v.Add(s, 1.0f);
  return v;
}

double OptimalQRight(int s, double gamma) {
  return -(1.0 - std::pow(gamma, kChain - 1 - s)) / (1.0 - gamma);
}

// Trains for `episodes` episodes; returns the number of updates made.
int64_t TrainChain(Dqn* dqn, int episodes) {
  Rng rng(99);
  const std::vector<int> valid = {0, 1};
  int64_t t = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    int s = 0;
    for (int step = 0; step < 30 && s != kChain - 1; ++step, ++t) {
      const int a = dqn->Act(OneHot(s), valid, dqn->config().epsilon.At(t), rng);
      const int s2 = a == 1 ? s + 1 : std::max(0, s - 1);
      Transition tr;
      tr.state = OneHot(s);
      tr.action = a;
      tr.reward = -1.0f;
      tr.discount = s2 == kChain - 1 ? 0.0f : static_cast<float>(dqn->config().gamma);
      tr.next = OneHot(s2);
      tr.next_valid = valid;
      dqn->Remember(tr);
      dqn->Update();
      s = s2;
    }
  }
  return dqn->updates();
}

DqnConfig ChainConfig(bool paper) {
  DqnConfig c = paper ? DqnConfig::Paper(16) : DqnConfig::Default(16);
  c.batch_size = 32;
  c.learn_starts = 32;
  c.target_sync = 50;
  c.adam.learning_rate = paper ? 1e-3 : 5e-3;  // no target network: smaller steps
  c.epsilon = {.start = 1.0, .end = 0.1, .decay_steps = 1000};
  c.seed = 4;
  return c;
}

void ExpectOptimal(const Dqn& dqn) {
  std::vector<MlpScalar> q;
  for (int s = 0; s + 1 < kChain; ++s) {
    EXPECT_EQ(dqn.Greedy(OneHot(s), std::vector<int>{0, 1}), 1) << "state " << s;
    dqn.QValues(OneHot(s), &q);
    EXPECT_NEAR(q[1], OptimalQRight(s, 0.9), 0.15) << "state " << s;
  }
}

TEST(DqnTest, LearnsChainToOptimumWithTargetNetworkAndMask) {
  Dqn dqn(kChain, 2, ChainConfig(false));
  const int64_t updates = TrainChain(&dqn, 300);
  EXPECT_LE(updates, 6000);
  ExpectOptimal(dqn);
}

TEST(DqnTest, PaperVariantLearnsChainToOptimum) {
  Dqn dqn(kChain, 2, ChainConfig(true));
  EXPECT_FALSE(dqn.config().target_network);
  EXPECT_FALSE(dqn.config().action_mask);
  TrainChain(&dqn, 1000);
  ExpectOptimal(dqn);
}

TEST(DqnTest, DoubleDqnLearnsChainToOptimum) {
  DqnConfig c = ChainConfig(false);
  c.double_dqn = true;
  Dqn dqn(kChain, 2, c);
  TrainChain(&dqn, 300);
  ExpectOptimal(dqn);
}

TEST(DqnTest, SaveLoadGivesIdenticalOutputs) {
  Dqn dqn(40, 7, DqnConfig::Default(7));
  const std::string bytes = SerializeNetwork(dqn.net(), R"({"encoder":"test"})");
  std::string meta;
  const Mlp loaded = DeserializeNetwork(bytes, &meta);
  EXPECT_EQ(meta, R"({"encoder":"test"})");
  EXPECT_TRUE(loaded == dqn.net());
  SparseBatch x;
  x.Clear(40);
  x.Add(3, 1.0f);
  x.Add(17, -0.25f);
  x.EndRow();
  EXPECT_EQ(loaded.Forward(x), dqn.net().Forward(x));  // bit-identical
  // Same bytes again (deterministic format).
  EXPECT_EQ(SerializeNetwork(loaded, meta), bytes);

  std::string corrupt = bytes;
  corrupt[corrupt.size() / 2] ^= 0x40;
  EXPECT_THROW(DeserializeNetwork(corrupt, nullptr), std::runtime_error);
  EXPECT_THROW(DeserializeNetwork(bytes.substr(0, bytes.size() - 1), nullptr), std::runtime_error);
  std::string wrong_version = bytes;
  wrong_version[8] = 9;
  EXPECT_THROW(DeserializeNetwork(wrong_version, nullptr), std::runtime_error);
}

// A weights file from its parts: magic, version, metadata, layer sizes, then `tail` raw bytes.
std::string WeightsHeader(uint32_t version, uint64_t meta_len, const std::vector<int32_t>& sizes) {
  ByteWriter w;
  w.PutArray("SKYDQN01", 8);
  w.Put<uint32_t>(version);
  w.Put<uint64_t>(meta_len);
  w.Put<uint32_t>(sizes.size());
  for (int32_t s : sizes) w.Put<int32_t>(s);
  return w.str();
}

std::string ErrorOf(const std::string& bytes) {
  try {
    DeserializeNetwork(bytes, nullptr, "w.weights");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(DqnTest, WeightsChecksumIsFnv1a64) {
  EXPECT_EQ(Fnv1a("", 0), 0xcbf29ce484222325ULL);  // the FNV-1a 64 offset basis
  EXPECT_EQ(Fnv1a("a", 1), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a("foobar", 6), 0x85944171f73967e8ULL);
  Dqn dqn(10, 3, DqnConfig::Default(3));
  const std::string bytes = SerializeNetwork(dqn.net(), "{}");
  uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  EXPECT_EQ(stored, Fnv1a(bytes.data(), bytes.size() - 8));
  uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  EXPECT_EQ(version, kDqnWeightsVersion);
  EXPECT_EQ(kDqnWeightsVersion, 2u);
}

TEST(DqnTest, VersionOneWeightsAreRefusedWithAClearMessage) {
  Dqn dqn(10, 3, DqnConfig::Default(3));
  std::string v1 = SerializeNetwork(dqn.net(), "{}");
  v1[8] = 1;  // version 1, checksummed with the old basis as version 1 wrote it
  const uint64_t old_sum = Fnv1a(v1.data(), v1.size() - 8, kLegacyFnvOffsetBasis);
  std::memcpy(v1.data() + v1.size() - 8, &old_sum, 8);
  const std::string err = ErrorOf(v1);
  EXPECT_NE(err.find("w.weights: weights format version 1 is no longer read"), std::string::npos)
      << err;
  EXPECT_NE(err.find("retrain"), std::string::npos) << err;
}

TEST(DqnTest, DeclaredSizesAreBoundedByTheFileBeforeAllocating) {
  // A billion weights (40,000 x 25,000): refused by the parameter limit.
  std::string err = ErrorOf(WeightsHeader(kDqnWeightsVersion, 0, {40000, 25000}));
  EXPECT_NE(err.find("w.weights: implausible parameter count 1000000000"), std::string::npos)
      << err;
  // 16,384 x 16,384 (2^28, within the limit): refused as the file does not hold them.
  err = ErrorOf(WeightsHeader(kDqnWeightsVersion, 0, {16384, 16384}));
  EXPECT_NE(err.find("network declares 268451840 entries of 4 bytes but only 0 bytes remain"),
            std::string::npos)
      << err;
  // Metadata declaring a billion bytes.
  err = ErrorOf(WeightsHeader(kDqnWeightsVersion, 1'000'000'000, {}));
  EXPECT_NE(err.find("truncated: need 1000000000 more bytes"), std::string::npos) << err;
}

TEST(DqnTest, StateRoundTripContinuesIdentically) {
  Dqn a(kChain, 2, ChainConfig(false));
  TrainChain(&a, 20);
  Dqn b(kChain, 2, ChainConfig(false));
  b.RestoreState(a.SerializeState());
  EXPECT_TRUE(a.net() == b.net());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.Update(), b.Update());
  EXPECT_TRUE(a.net() == b.net());
}

// One state, three actions; the teacher takes action 2 and pays -1 (terminal). TD alone learns
// Q(s, 2) = -1 and leaves the untried actions near their initial ~0, so the greedy action is not
// the teacher's; with the large-margin loss action 2 scores at least the margin above the others.
// The one-state, three-action learner of the margin tests: margin 0.5, large-margin weight
// `weight`.
DqnConfig MarginConfig(double weight) {
  DqnConfig c = DqnConfig::Default(8);
  c.learn_starts = 1;
  c.batch_size = 16;
  c.adam.learning_rate = 5e-3;
  c.output_init_scale = 0.1;
  c.demo_weight = weight;
  c.margin = 0.5;
  c.seed = 7;
  return c;
}

TEST(DqnTest, LargeMarginLossMovesTheGreedyActionToTheTeachers) {
  for (const double weight : {0.0, 1.0}) {
    Dqn dqn(4, 3, MarginConfig(weight));
    Transition t;
    t.state = OneHot(1);
    t.action = 2;
    t.reward = -1.0f;
    t.discount = 0.0f;
    t.valid = {0, 1, 2};
    dqn.RememberDemo(t);
    EXPECT_EQ(dqn.memory().size(), 0);
    EXPECT_EQ(dqn.demos().size(), 1);
    for (int i = 0; i < 400; ++i) ASSERT_GE(dqn.Update(), 0.0);  // demonstrations alone train
    std::vector<MlpScalar> q;
    dqn.QValues(t.state, &q);
    EXPECT_NEAR(q[2], -1.0, 0.1) << "TD still fits the teacher's return, weight " << weight;
    if (weight == 0.0) {
      EXPECT_NE(dqn.Greedy(t.state, t.valid), 2) << q[0] << " " << q[1] << " " << q[2];
    } else {
      EXPECT_EQ(dqn.Greedy(t.state, t.valid), 2);
      EXPECT_GE(q[2] - std::max(q[0], q[1]), 0.45) << q[0] << " " << q[1] << " " << q[2];
      EXPECT_LT(dqn.last_margin_loss(), 0.05);
    }
  }
  // A teacher's action outside its own allowed list is refused.
  Dqn dqn(4, 3, DqnConfig::Default(8));
  Transition bad;
  bad.state = OneHot(0);
  bad.action = 1;
  bad.valid = {0, 2};
  EXPECT_THROW(dqn.RememberDemo(bad), std::invalid_argument);
}

// Demonstrations are part of the learner's state: a restored learner draws the same mixed
// minibatches and stays bit-identical.
TEST(DqnTest, StateWithDemonstrationsRoundTripsIdentically) {
  Dqn a(kChain, 2, ChainConfig(false));
  TrainChain(&a, 10);
  for (int s = 0; s + 1 < kChain; ++s) {
    Transition t;
    t.state = OneHot(s);
    t.action = 1;
    t.reward = -1.0f;
    t.discount = s + 2 == kChain ? 0.0f : 0.9f;
    t.next = OneHot(s + 1);
    t.next_valid = {0, 1};
    t.valid = {0, 1};
    a.RememberDemo(t);
  }
  Dqn b(kChain, 2, ChainConfig(false));
  b.RestoreState(a.SerializeState());
  EXPECT_EQ(b.demos().size(), kChain - 1);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.Update(), b.Update());
  EXPECT_TRUE(a.net() == b.net());
}

// A DAgger label: the drone took action 0 (paying -1, terminal) while the teacher says 2. TD fits
// Q(s, 0) = -1 on the action taken; the large-margin loss ranks the teacher's action 2 first.
// The label survives a state round trip (replay memory version 3), and an older memory without
// labels still serialises as version 2.
TEST(DqnTest, ADaggerLabelTrainsTdOnTheActionAndTheMarginOnTheTeachers) {
  const DqnConfig c = MarginConfig(1.0);
  Dqn dqn(4, 3, c);
  Transition t;
  t.state = OneHot(1);
  t.action = 0;
  t.expert = 2;
  t.reward = -1.0f;
  t.discount = 0.0f;
  t.valid = {0, 1, 2};
  dqn.RememberDemo(t);
  EXPECT_EQ(dqn.demos().at(0).margin_action(), 2);
  Dqn copy(4, 3, c);
  copy.RestoreState(dqn.SerializeState());
  EXPECT_EQ(copy.demos().at(0).expert, 2);
  for (int i = 0; i < 400; ++i) ASSERT_GE(dqn.Update(), 0.0);
  std::vector<MlpScalar> q;
  dqn.QValues(t.state, &q);
  EXPECT_NEAR(q[0], -1.0, 0.1) << "TD fits the return of the action taken";
  EXPECT_EQ(dqn.Greedy(t.state, t.valid), 2) << q[0] << " " << q[1] << " " << q[2];
  EXPECT_GE(q[2] - std::max(q[0], q[1]), 0.45) << q[0] << " " << q[1] << " " << q[2];
  // The teacher's label must be allowed; the action taken need not be among `valid`'s first.
  Transition bad = t;
  bad.expert = 3;
  EXPECT_THROW(dqn.RememberDemo(bad), std::invalid_argument);
  // Version bytes: 3 with a label, 2 without one (older checkpoints re-serialise unchanged).
  ReplayMemory labelled(4), plain(4);
  labelled.Push(t);
  Transition unlabelled = t;
  unlabelled.expert = -1;
  plain.Push(unlabelled);
  const auto version = [](const std::string& bytes) {
    uint32_t v = 0;
    std::memcpy(&v, bytes.data() + sizeof(uint32_t), sizeof v);
    return v;
  };
  EXPECT_EQ(version(labelled.Serialize()), 3u);
  EXPECT_EQ(version(plain.Serialize()), 2u);
  EXPECT_EQ(ReplayMemory::Deserialize(labelled.Serialize()).at(0), t);
  std::string corrupt = labelled.Serialize();
  const int32_t minus_two = -2;
  std::memcpy(corrupt.data() + corrupt.size() - sizeof(int32_t), &minus_two, sizeof minus_two);
  EXPECT_THROW(ReplayMemory::Deserialize(corrupt), std::runtime_error);
}

TEST(DqnTest, EpsilonScheduleIsLinearThenConstant) {
  EpsilonSchedule e{.start = 1.0, .end = 0.1, .decay_steps = 10};
  EXPECT_DOUBLE_EQ(e.At(0), 1.0);
  EXPECT_NEAR(e.At(5), 0.55, 1e-12);
  EXPECT_DOUBLE_EQ(e.At(10), 0.1);
  EXPECT_DOUBLE_EQ(e.At(1000), 0.1);
}

// Prioritised replay: the learner learns the chain with it as without it.
TEST(DqnTest, PrioritizedReplayLearnsChainToOptimum) {
  DqnConfig c = ChainConfig(false);
  c.prioritized = true;
  c.priority_beta_updates = 3000;
  Dqn dqn(kChain, 2, c);
  TrainChain(&dqn, 300);
  ExpectOptimal(dqn);
}

// Prioritised replay on a memory of 20 terminal transitions, one of them with a large reward
// (a large TD error): new transitions enter at the largest priority so far; an update draws in
// proportion to p^alpha, weighs each draw by (N P(i))^-beta over the batch's largest such weight,
// and stores (|TD| + eps)^alpha as the drawn transitions' new priority; the surprising transition
// is then drawn far more often than uniformly.
TEST(DqnTest, PrioritizedReplayDrawsByTdErrorWithImportanceWeights) {
  DqnConfig c = DqnConfig::Default(8);
  c.learn_starts = 1;
  c.batch_size = 8;
  c.adam.learning_rate = 1e-4;
  c.prioritized = true;
  c.priority_alpha = 0.7;
  c.priority_beta = 0.5;
  c.priority_beta_updates = 100;
  c.priority_eps = 0.01;
  c.seed = 5;
  Dqn dqn(20, 2, c);
  constexpr int kN = 20;
  constexpr int kSurprise = 7;
  for (int s = 0; s < kN; ++s) {
    Transition t;
    t.state = OneHot(s);
    t.action = 0;
    t.reward = s == kSurprise ? 50.0f : 0.0f;
    t.discount = 0.0f;
    dqn.Remember(t);
    EXPECT_DOUBLE_EQ(dqn.priority(s), 1.0) << "new transitions: the largest p so far (1)";
  }
  EXPECT_DOUBLE_EQ(dqn.Beta(), 0.5);
  std::vector<int> drawn(kN, 0);
  for (int u = 0; u < 200; ++u) {
    std::vector<double> before(kN);
    double total = 0.0;
    for (int i = 0; i < kN; ++i) before[i] = dqn.priority(i), total += before[i];
    const double beta = dqn.Beta();
    std::vector<MlpScalar> q_before(kN);
    std::vector<MlpScalar> q;
    for (int i = 0; i < kN; ++i) dqn.QValues(OneHot(i), &q), q_before[i] = q[0];
    ASSERT_GE(dqn.Update(), 0.0);
    const std::vector<int>& samples = dqn.last_samples();
    const std::vector<double>& w = dqn.last_weights();
    ASSERT_EQ(samples.size(), 8u);
    ASSERT_EQ(w.size(), 8u);
    double w_max = 0.0;
    std::vector<double> raw(8);
    for (int j = 0; j < 8; ++j) {
      raw[j] = std::pow(kN * before[samples[j]] / total, -beta);
      w_max = std::max(w_max, raw[j]);
    }
    for (int j = 0; j < 8; ++j) {
      EXPECT_NEAR(w[j], raw[j] / w_max, 1e-9) << "update " << u << " sample " << j;
      ++drawn[samples[j]];
      // The new priority is the TD error before the step (Q was q_before, the target the reward).
      const double td = std::abs(q_before[samples[j]] - (samples[j] == kSurprise ? 50.0 : 0.0));
      EXPECT_NEAR(dqn.priority(samples[j]), std::pow(td + 0.01, 0.7), 1e-3 * (1 + td));
    }
  }
  EXPECT_DOUBLE_EQ(dqn.Beta(), 1.0);  // annealed after priority_beta_updates
  // Uniform drawing would give the surprise 1,600 / 20 = 80 draws.
  EXPECT_GT(drawn[kSurprise], 400) << "the large-TD transition is replayed more";
}

// A prioritised learner's checkpoint keeps the priorities: the restored one draws the same
// batches and stays bit-identical; a checkpoint of the other kind is refused.
TEST(DqnTest, PrioritizedStateRoundTripsIdentically) {
  DqnConfig c = ChainConfig(false);
  c.prioritized = true;
  Dqn a(kChain, 2, c);
  TrainChain(&a, 20);
  Dqn b(kChain, 2, c);
  b.RestoreState(a.SerializeState());
  for (int i = 0; i < a.memory().size(); ++i) EXPECT_EQ(a.priority(i), b.priority(i));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.Update(), b.Update());
  EXPECT_TRUE(a.net() == b.net());
  Dqn uniform(kChain, 2, ChainConfig(false));
  EXPECT_THROW(uniform.RestoreState(a.SerializeState()), std::runtime_error);
  EXPECT_THROW(b.RestoreState(uniform.SerializeState()), std::runtime_error);
  // Clearing the memory clears its priorities.
  a.ClearMemory();
  EXPECT_EQ(a.memory().size(), 0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.priority(i), 0.0);
}

}  // namespace
}  // namespace skylane
