// A room ending thousands of episodes per second writes a summary line every few seconds (on a
// fake clock), not one line per episode; its first 10 episodes still get a line each, and the
// summaries account for every episode.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "common/core/rules.h"
#include "common/maps/map_file.h"
#include "server/lockstep.h"

namespace skylane::server {
namespace {

using Clock = Lockstep::Clock;

struct Listener : LockstepListener {
  bool next = false;
  void OnEpisodeStart(uint64_t, const Task&) override {}
  void OnObservationDue(DroneId, ParticipantId) override {}
  void OnStepTimeout(DroneId, ParticipantId) override {}
  void OnEvicted(ParticipantId, const std::vector<DroneId>&, int) override {}
  void OnStepResult(const StepResult&, const std::vector<wire::Event>&,
                    const std::vector<NodeId>&) override {}
  void OnEpisodeEnd(uint64_t, bool, uint64_t) override {}
  void OnDeadlineSet() override {}
  void ScheduleIdleStep(uint64_t, int) override {}
  void ScheduleNextEpisode() override { next = true; }
  void OnFinished(uint64_t) override {}
};

// The log lines of the test, captured from the default logger.
class CapturedLog {
 public:
  CapturedLog() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out_);
    sink->set_pattern("%v");
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::vector<std::string> Lines(const std::string& containing) const {
    std::vector<std::string> out;
    std::istringstream in(out_.str());
    for (std::string line; std::getline(in, line);) {
      if (line.find(containing) != std::string::npos) out.push_back(line);
    }
    return out;
  }

 private:
  std::ostringstream out_;
  std::shared_ptr<spdlog::logger> previous_;
};

TEST(LockstepLog, ThousandsOfEpisodesWriteAFewSummaryLinesThatCountEveryEpisode) {
  CapturedLog log;
  const Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  RoomSpec spec;
  spec.name = "fast";
  spec.map = "near-grid9";
  spec.num_drones = 1;
  spec.seed = 3;
  spec.max_steps = 1;  // every episode: one step, truncated
  spec.step_timeout_ms = 100;
  Listener listener;
  Clock::time_point now = Clock::time_point() + std::chrono::hours(1);
  Lockstep lockstep(spec, map.graph, listener, 0, [&] { return now; });
  ASSERT_TRUE(lockstep.Claim(7, {0}, 0).ok());
  lockstep.StartFlying(7, {0});
  constexpr int kEpisodes = 3000;
  for (int e = 0; e < kEpisodes; ++e) {
    ASSERT_TRUE(lockstep.running());
    const auto out = lockstep.Act(7, 0, lockstep.episode(), lockstep.world().step(),
                                  IdleAction(lockstep.world().drones()[0]));
    ASSERT_TRUE(out.ok()) << out.message;
    ASSERT_TRUE(listener.next);
    listener.next = false;
    // 3,000 episodes in 9 s of the fake clock: 3 ms each.
    now += std::chrono::milliseconds(3);
    lockstep.MaybeStartEpisode();
  }
  lockstep.Close();  // the last episode (started, not finished) is aborted; the summary flushes
  const auto lines = log.Lines("room fast: episode");
  // The first 10 episodes alone, a summary after each 5 s (one, at 5 s of 9), the rest at close.
  constexpr std::size_t kAlone = 10;
  ASSERT_GE(lines.size(), kAlone + 1);
  EXPECT_LE(lines.size(), kAlone + 3) << lines.size() << " lines for " << kEpisodes << " episodes";
  EXPECT_EQ(lines[0],
            "room fast: episode 0 truncated: 1 steps, 0/1 arrived, team cost 1, "
            "0 collision(s) (max steps)");
  EXPECT_EQ(lines[kAlone - 1].rfind("room fast: episode 9 truncated", 0), 0u) << lines[kAlone - 1];
  // Every episode is counted once: the summaries' ranges and counts cover 10..kEpisodes.
  const std::regex summary(
      R"(room fast: episodes (\d+)-(\d+): (\d+) in .*: (\d+) terminated, (\d+) truncated, (\d+) aborted)");
  uint64_t counted = kAlone, next_first = kAlone, aborted = 0;
  for (std::size_t i = kAlone; i < lines.size(); ++i) {
    std::smatch m;
    ASSERT_TRUE(std::regex_search(lines[i], m, summary)) << lines[i];
    EXPECT_EQ(std::stoull(m[1]), next_first) << lines[i];
    const uint64_t n = std::stoull(m[3]);
    EXPECT_EQ(std::stoull(m[2]) - std::stoull(m[1]) + 1, n);
    EXPECT_EQ(std::stoull(m[4]) + std::stoull(m[5]) + std::stoull(m[6]), n);
    aborted += std::stoull(m[6]);
    next_first += n;
    counted += n;
  }
  EXPECT_EQ(counted, kEpisodes + 1u);  // and the one cut by Close
  EXPECT_EQ(aborted, 1u);
}

TEST(LockstepLog, SlowRoomsStillLogEveryEpisode) {
  CapturedLog log;
  const Map map = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  RoomSpec spec;
  spec.name = "slow";
  spec.map = "near-grid9";
  spec.num_drones = 1;
  spec.seed = 3;
  spec.max_steps = 1;
  spec.step_timeout_ms = 100;
  Listener listener;
  Clock::time_point now = Clock::time_point() + std::chrono::hours(1);
  Lockstep lockstep(spec, map.graph, listener, 0, [&] { return now; });
  ASSERT_TRUE(lockstep.Claim(7, {0}, 0).ok());
  lockstep.StartFlying(7, {0});
  for (int e = 0; e < 15; ++e) {
    lockstep.Act(7, 0, lockstep.episode(), lockstep.world().step(),
                 IdleAction(lockstep.world().drones()[0]));
    now += std::chrono::seconds(6);  // one episode per 6 s: each gets its own line
    lockstep.MaybeStartEpisode();
  }
  const auto lines = log.Lines("room slow: episode ");
  ASSERT_EQ(lines.size(), 15u);
  EXPECT_NE(lines[14].find("room slow: episode 14 truncated"), std::string::npos) << lines[14];
}

}  // namespace
}  // namespace skylane::server
