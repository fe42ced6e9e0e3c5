// A drone's checks on a relayed policy update: sizes against the payload before allocating, a
// size cap, and report text that is always a valid proto3 string.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <string>

#include "client/policy_guard.h"
#include "common/learn/dqn.h"
#include "common/learn/mlp.h"

namespace skylane::client {
namespace {

std::string Weights() { return SerializeNetwork(Mlp({12, 5, 3}, 1), R"({"test":true})"); }

TEST(PolicyGuard, AcceptsARealNetworkAndOtherFormatsWithinTheCap) {
  const std::string w = Weights();
  EXPECT_FALSE(CheckPolicyUpdate(kDqnWeightsFormat, w).has_value());
  EXPECT_FALSE(CheckPolicyUpdate("skylane.search.v1", "paper").has_value());
  EXPECT_TRUE(CheckPolicyUpdate("skylane.search.v1", std::string(101, 'x'), 100).has_value());
}

TEST(PolicyGuard, RefusesAShortPayloadDeclaringAHugeLayerBeforeAllocating) {
  // The 34-byte update of the probe: magic, version 1, empty metadata, 2 layers of 2^30 - 1.
  std::string bad("SKYDQN01", 8);
  const uint32_t version = 1, layers = 2;
  const uint64_t meta = 0;
  const int32_t huge = (1 << 30) - 1;
  bad.append(reinterpret_cast<const char*>(&version), 4);
  bad.append(reinterpret_cast<const char*>(&meta), 8);
  bad.append(reinterpret_cast<const char*>(&layers), 4);
  bad.append(reinterpret_cast<const char*>(&huge), 4);
  bad.append(reinterpret_cast<const char*>(&huge), 4);
  bad.append(2, '\0');
  ASSERT_EQ(bad.size(), 34u);
  const auto start = std::chrono::steady_clock::now();
  const auto why = CheckPolicyUpdate(kDqnWeightsFormat, bad);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(50));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("payload"), std::string::npos) << *why;
}

TEST(PolicyGuard, RefusesTruncatedExtendedAndForeignBytes) {
  const std::string w = Weights();
  EXPECT_TRUE(CheckPolicyUpdate(kDqnWeightsFormat, w.substr(0, w.size() - 1)).has_value());
  EXPECT_TRUE(CheckPolicyUpdate(kDqnWeightsFormat, w + "x").has_value());
  EXPECT_TRUE(CheckPolicyUpdate(kDqnWeightsFormat, "not weights at all").has_value());
  EXPECT_TRUE(CheckPolicyUpdate(kDqnWeightsFormat, w.substr(0, 10)).has_value());
  std::string bad_meta = w;
  const uint64_t long_meta = uint64_t{1} << 40;
  std::memcpy(bad_meta.data() + 12, &long_meta, 8);
  EXPECT_TRUE(CheckPolicyUpdate(kDqnWeightsFormat, bad_meta).has_value());
}

TEST(PolicyGuard, PrintableTextIsAsciiAndCapped) {
  EXPECT_EQ(PrintableText("ok rule 'x'"), "ok rule 'x'");
  EXPECT_EQ(PrintableText(std::string("a\xff\x00z\n", 5)), "a??z?");
  EXPECT_EQ(PrintableText(std::string(500, 'a')).size(), 200u);
}

}  // namespace
}  // namespace skylane::client
