// Smoke test of the benchmark binaries (tools/bench/): they run with a tiny budget and report
// sane figures. Nothing here looks at time.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

std::string Bin(const std::string& name) { return std::string(SKYLANE_BIN_DIR) + "/" + name; }

// Runs a command, returns its stdout; `rc` receives the exit status.
std::string RunCommand(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    *rc = -1;
    return out;
  }
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  *rc = pclose(p);
  return out;
}

TEST(BenchSmoke, WorldBenchmarkRunsAndCountsDroneSteps) {
  const std::string bin = Bin("skylane-bench-world");
  if (!std::filesystem::exists(bin)) GTEST_SKIP() << bin << " not built (SKYLANE_BUILD_BENCHMARKS)";
  int rc = 0;
  const std::string out =
      RunCommand(bin + " --benchmark_filter='BM_WorldStepRandom/nodes:43/drones:3/kind:1$'" +
                     " --benchmark_min_time=0.001 --benchmark_format=json 2>/dev/null",
                 &rc);
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j["benchmarks"].size(), 1u) << out;
  const auto& b = j["benchmarks"][0];
  EXPECT_GT(b["iterations"].get<double>(), 0);
  EXPECT_GT(b["drone_steps/s"].get<double>(), 0);
  // At most the 3 drones act in a step, and at least one (an episode restarts when all are gone).
  EXPECT_GT(b["active/step"].get<double>(), 0.0);
  EXPECT_LE(b["active/step"].get<double>(), 3.0);
}

TEST(BenchSmoke, PathsToolGivesTheSameDistancesWithBothMethods) {
  const std::string bin = Bin("skylane-bench-paths");
  if (!std::filesystem::exists(bin)) GTEST_SKIP() << bin << " not built";
  int rc_fw = 0, rc_dj = 0;
  const auto fw =
      nlohmann::json::parse(RunCommand(bin + " --nodes 120 --method fw --goals 50", &rc_fw));
  const auto dj =
      nlohmann::json::parse(RunCommand(bin + " --nodes 120 --method dijkstra --goals 50", &rc_dj));
  ASSERT_EQ(rc_fw, 0);
  ASSERT_EQ(rc_dj, 0);
  EXPECT_EQ(fw["nodes"], 120);
  EXPECT_EQ(fw["goals"], 50);
  EXPECT_GT(fw["checksum"].get<long>(), 0);
  EXPECT_EQ(fw["checksum"], dj["checksum"]);  // sum of d(start_0, goal_k) over the goals
}

}  // namespace
