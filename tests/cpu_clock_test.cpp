// The CPU clocks (common/core/cpu_clock.h): they count CPU spent, not time passed.
#include "common/core/cpu_clock.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

namespace skylane {
namespace {

// Spins until the thread's CPU clock has advanced by `ms` (or a generous iteration cap).
double Burn(double ms) {
  const double t0 = ThreadCpuMs();
  volatile double x = 1.0;
  for (long i = 0; i < 4000000000L && ThreadCpuMs() - t0 < ms; ++i) x = std::sqrt(x + 1.0);
  return ThreadCpuMs() - t0;
}

TEST(CpuClock, ThreadClockAdvancesWithWorkAndTheProcessClockCountsIt) {
  const double p0 = ProcessCpuSeconds();
  const double spent = Burn(20.0);
  const double process = ProcessCpuSeconds() - p0;
  EXPECT_GE(spent, 20.0);
  // The process clock sums every thread, this one included (1 ms for clock granularity).
  EXPECT_GE(process * 1e3, spent - 1.0);
}

TEST(CpuClock, ThreadClockStandsStillWhileTheThreadSleeps) {
  const double t0 = ThreadCpuMs();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const double spent = ThreadCpuMs() - t0;
  EXPECT_GE(spent, 0.0);
  EXPECT_LT(spent, 100.0);  // a sleeping thread uses next to no CPU, however loaded the machine
}

TEST(CpuClock, EachThreadHasItsOwnClock) {
  const double mine0 = ThreadCpuMs();
  double other = 0.0;
  std::thread worker([&] { other = Burn(30.0); });
  worker.join();  // this thread waits (no CPU) while the worker burns 30 ms of its own
  EXPECT_GE(other, 30.0);
  EXPECT_LT(ThreadCpuMs() - mine0, 15.0);
}

}  // namespace
}  // namespace skylane
