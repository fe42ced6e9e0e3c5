// The lockstep without sockets: claims, who must act, deadlines (on a fake clock), eviction of
// stalled controllers, and the same transcript as an in-process World.
#include "server/lockstep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "common/core/rules.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"

namespace skylane::server {
namespace {

using Clock = Lockstep::Clock;

// Records every call; scheduled work runs when the test calls RunScheduled().
struct Recorder : LockstepListener {
  struct Step {
    StepResult result;
    std::vector<wire::Event> server_events;
    std::vector<NodeId> applied;
  };
  std::vector<uint64_t> starts;
  std::vector<std::pair<DroneId, ParticipantId>> observations;  // since the last Clear()
  std::vector<std::pair<DroneId, ParticipantId>> timeouts;
  std::vector<std::pair<ParticipantId, std::vector<DroneId>>> evictions;
  std::vector<Step> steps;
  std::vector<std::pair<uint64_t, bool>> ends;  // episode, aborted
  std::vector<uint64_t> hashes;
  int deadlines = 0;
  bool idle_step = false;
  uint64_t idle_episode = 0;
  int idle_at = 0;
  bool next_episode = false;
  uint64_t finished = 0;

  void OnEpisodeStart(uint64_t episode, const Task&) override { starts.push_back(episode); }
  void OnObservationDue(DroneId d, ParticipantId o) override { observations.emplace_back(d, o); }
  void OnStepTimeout(DroneId d, ParticipantId o) override { timeouts.emplace_back(d, o); }
  void OnEvicted(ParticipantId o, const std::vector<DroneId>& drones, int) override {
    evictions.emplace_back(o, drones);
  }
  void OnStepResult(const StepResult& r, const std::vector<wire::Event>& e,
                    const std::vector<NodeId>& a) override {
    steps.push_back({r, e, a});
  }
  void OnEpisodeEnd(uint64_t episode, bool aborted, uint64_t hash) override {
    ends.emplace_back(episode, aborted);
    hashes.push_back(hash);
  }
  void OnDeadlineSet() override { ++deadlines; }
  void ScheduleIdleStep(uint64_t episode, int step) override {
    idle_step = true;
    idle_episode = episode;
    idle_at = step;
  }
  void ScheduleNextEpisode() override { next_episode = true; }
  void OnFinished(uint64_t episodes) override { finished = episodes; }
};

class LockstepTest : public ::testing::Test {
 protected:
  void Make(int drones, uint32_t evict_after = 0, uint64_t max_episodes = 0) {
    map_ = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
    RoomSpec spec;
    spec.name = "t";
    spec.map = "near-grid9";
    spec.num_drones = drones;
    spec.seed = 3;
    spec.max_steps = 40;
    spec.step_timeout_ms = 100;
    spec.max_episodes = max_episodes;
    lockstep_ =
        std::make_unique<Lockstep>(spec, map_.graph, rec_, evict_after, [this] { return now_; });
  }
  void ClaimAndFly(ParticipantId who, std::vector<DroneId> ids) {
    const auto out = lockstep_->Claim(who, ids, 0);
    ASSERT_TRUE(out.ok()) << out.message;
    lockstep_->StartFlying(who, out.added);
  }
  NodeId Wait(DroneId d) const { return IdleAction(lockstep_->world().drones()[d]); }
  LockstepOutcome Act(ParticipantId who, DroneId d, NodeId target) {
    return lockstep_->Act(who, d, lockstep_->episode(), lockstep_->world().step(), target);
  }

  Map map_;
  Recorder rec_;
  Clock::time_point now_ = Clock::time_point() + std::chrono::hours(1);
  std::unique_ptr<Lockstep> lockstep_;
};

TEST_F(LockstepTest, FirstEpisodeWaitsForEveryDroneThenAsksEachController) {
  Make(2);
  ClaimAndFly(7, {0});
  EXPECT_FALSE(lockstep_->running());
  EXPECT_TRUE(rec_.starts.empty());
  ClaimAndFly(8, {1});
  ASSERT_TRUE(lockstep_->running());
  EXPECT_EQ(rec_.starts, std::vector<uint64_t>{0});
  const std::vector<std::pair<DroneId, ParticipantId>> due = {{0, 7}, {1, 8}};
  EXPECT_EQ(rec_.observations, due);
  EXPECT_EQ(rec_.deadlines, 1);
  EXPECT_EQ(lockstep_->deadline(), now_ + std::chrono::milliseconds(100));
  EXPECT_TRUE(lockstep_->Awaiting(0));
  EXPECT_TRUE(lockstep_->Awaiting(1));
}

TEST_F(LockstepTest, StepsWhenEveryControlledDroneActedAndReportsAppliedTargets) {
  Make(2);
  ClaimAndFly(7, {0, 1});
  ASSERT_TRUE(lockstep_->running());
  const NodeId far = map_.graph->NumNodes() + 5;  // out of range: reported, the drone waits
  const NodeId wait0 = Wait(0);
  EXPECT_EQ(Act(7, 0, far).code, wire::INVALID_NODE);
  EXPECT_TRUE(rec_.steps.empty());
  EXPECT_EQ(Act(7, 0, wait0).code, wire::DUPLICATE_ACTION);
  EXPECT_TRUE(Act(7, 1, Wait(1)).ok());
  ASSERT_EQ(rec_.steps.size(), 1u);
  EXPECT_EQ(rec_.steps[0].applied[0], wait0);  // what the world flew, not the raw request
  EXPECT_TRUE(rec_.steps[0].server_events.empty());
  EXPECT_EQ(lockstep_->world().step(), 1);
  EXPECT_EQ(lockstep_->Act(7, 0, 0, 0, wait0).code, wire::STALE_ACTION);  // step 0 is over
}

TEST_F(LockstepTest, ClaimAndActErrors) {
  Make(2);
  EXPECT_EQ(lockstep_->Claim(7, {2}, 0).code, wire::DRONE_OUT_OF_RANGE);
  EXPECT_EQ(lockstep_->Claim(7, {}, 0).code, wire::DRONE_OUT_OF_RANGE);
  EXPECT_EQ(lockstep_->Claim(7, {}, 3).code, wire::DRONE_TAKEN);
  ClaimAndFly(7, {0});
  const auto taken = lockstep_->Claim(8, {0}, 0);
  EXPECT_EQ(taken.code, wire::DRONE_TAKEN);
  EXPECT_EQ(taken.holder, 7u);
  EXPECT_EQ(lockstep_->Release(8, {0}).code, wire::NOT_YOUR_DRONE);
  EXPECT_EQ(lockstep_->Act(8, 0, 0, 0, 0).code, wire::NOT_YOUR_DRONE);
  EXPECT_EQ(lockstep_->Act(7, 0, 0, 0, 0).code, wire::STALE_ACTION);  // no episode yet
  const auto released = lockstep_->Release(7, {0});
  EXPECT_TRUE(released.ok());
  EXPECT_TRUE(released.drones.empty());
  EXPECT_EQ(lockstep_->NumClaimed(), 0);
}

TEST_F(LockstepTest, DeadlineOnTheFakeClockTimesOutTheSilentDrone) {
  Make(2);
  ClaimAndFly(7, {0});
  ClaimAndFly(8, {1});
  ASSERT_TRUE(Act(8, 1, Wait(1)).ok());
  now_ += std::chrono::milliseconds(99);
  EXPECT_FALSE(lockstep_->OnDeadline());  // not yet: arm again
  EXPECT_TRUE(rec_.steps.empty());
  now_ += std::chrono::milliseconds(2);
  EXPECT_TRUE(lockstep_->OnDeadline());
  ASSERT_EQ(rec_.steps.size(), 1u);
  const std::vector<std::pair<DroneId, ParticipantId>> timed_out = {{0, 7}};
  EXPECT_EQ(rec_.timeouts, timed_out);
  ASSERT_EQ(rec_.steps[0].server_events.size(), 1u);
  EXPECT_EQ(rec_.steps[0].server_events[0].type(), wire::EVENT_TIMEOUT);
  EXPECT_EQ(rec_.steps[0].server_events[0].drone(), 0);
}

TEST_F(LockstepTest, StalledControllerIsEvictedAfterConsecutiveTimeoutsAndItsDroneRetaken) {
  Make(2, /*evict_after=*/3);
  ClaimAndFly(7, {0});
  ClaimAndFly(8, {1});
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(lockstep_->running());
    ASSERT_EQ(rec_.evictions.size(), 0u) << "after " << i << " timeouts";
    if (lockstep_->Awaiting(1)) {
      ASSERT_TRUE(Act(8, 1, Wait(1)).ok());
    }
    now_ += std::chrono::milliseconds(101);
    ASSERT_TRUE(lockstep_->OnDeadline());
  }
  ASSERT_EQ(rec_.evictions.size(), 1u);
  EXPECT_EQ(rec_.evictions[0].first, 7u);
  EXPECT_EQ(rec_.evictions[0].second, std::vector<DroneId>{0});
  EXPECT_EQ(lockstep_->owner(0), kNobody);
  EXPECT_TRUE(lockstep_->running());  // participant 8 keeps the room going
  // The next step no longer waits for drone 0: it is uncontrolled.
  EXPECT_FALSE(lockstep_->Awaiting(0));
  rec_.observations.clear();
  ClaimAndFly(9, {0});  // another client takes it over and is asked at once
  EXPECT_EQ(lockstep_->owner(0), 9u);
  if (lockstep_->world().drones()[0].Active()) {
    const std::vector<std::pair<DroneId, ParticipantId>> due = {{0, 9}};
    EXPECT_EQ(rec_.observations, due);
  }
}

TEST_F(LockstepTest, ActingResetsTheTimeoutCount) {
  Make(1, /*evict_after=*/2);
  ClaimAndFly(7, {0});
  for (int i = 0; i < 6 && lockstep_->running(); ++i) {
    if (i % 2 == 0) {
      now_ += std::chrono::milliseconds(101);
      ASSERT_TRUE(lockstep_->OnDeadline());
    } else if (lockstep_->Awaiting(0)) {
      ASSERT_TRUE(Act(7, 0, Wait(0)).ok());
    }
  }
  EXPECT_TRUE(rec_.evictions.empty());
}

TEST_F(LockstepTest, LastControllerLeavingAbortsAndUncontrolledDronesAreReported) {
  Make(2);
  ClaimAndFly(7, {0});
  ClaimAndFly(8, {1});
  EXPECT_EQ(lockstep_->Leave(8), std::vector<DroneId>{1});
  ASSERT_TRUE(Act(7, 0, Wait(0)).ok());  // nobody else to wait for: steps
  ASSERT_EQ(rec_.steps.size(), 1u);
  ASSERT_EQ(rec_.steps[0].server_events.size(), 1u);
  EXPECT_EQ(rec_.steps[0].server_events[0].type(), wire::EVENT_UNCONTROLLED);
  EXPECT_EQ(lockstep_->Leave(7), std::vector<DroneId>{0});
  ASSERT_EQ(rec_.ends.size(), 1u);
  EXPECT_TRUE(rec_.ends[0].second);
  EXPECT_FALSE(lockstep_->running());
}

TEST_F(LockstepTest, SameTranscriptAsTheWorldAndFinishesAfterMaxEpisodes) {
  Make(3, 0, /*max_episodes=*/2);
  ClaimAndFly(7, {0, 1, 2});
  auto paths = std::make_shared<ShortestPaths>(map_.graph);
  SearchPolicy policy(paths);
  World world(map_.graph, WorldConfig{.vanish_at_goal = true,
                                      .on_collision = CollisionMode::kEndEpisode,
                                      .max_steps = 40});
  for (uint64_t k = 0; k < 2; ++k) {
    ASSERT_TRUE(lockstep_->running());
    world.Reset(GenerateTask(map_.graph->NumNodes(), 3, 3, k));
    wire::TranscriptHash local;
    while (lockstep_->running() && lockstep_->episode() == k) {
      std::vector<NodeId> joint(3);
      for (DroneId d = 0; d < 3; ++d) joint[d] = policy.Act(Observe(lockstep_->world(), d));
      for (DroneId d = 0; d < 3; ++d) {
        if (lockstep_->Awaiting(d)) {
          ASSERT_TRUE(Act(7, d, joint[d]).ok());
        }
      }
      if (lockstep_->running() && rec_.idle_step) {
        rec_.idle_step = false;
        lockstep_->StepIfNobodyWaits(rec_.idle_episode, rec_.idle_at);
      }
      local.Add(world.Step(joint));
    }
    ASSERT_EQ(rec_.ends.size(), k + 1);
    EXPECT_FALSE(rec_.ends[k].second);
    EXPECT_EQ(rec_.hashes[k], local.value()) << "episode " << k;
    if (k == 0) {
      ASSERT_TRUE(rec_.next_episode);
      lockstep_->MaybeStartEpisode();
    }
  }
  EXPECT_EQ(rec_.finished, 2u);
}

// A lifelong room: episode k flies the order stream seeded (seed, k), the same transcript and
// the same order events as that world in process; idle drones need no action, and the step
// result on the wire carries the order events and each drone's current order.
TEST_F(LockstepTest, LifelongRoomFliesTheSeededOrdersOfEachEpisode) {
  map_ = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  RoomSpec spec;
  spec.name = "l";
  spec.map = "near-grid9";
  spec.num_drones = 3;
  spec.seed = 5;
  spec.max_steps = 60;
  spec.step_timeout_ms = 100;
  spec.max_episodes = 2;
  spec.lifelong = true;
  spec.order_rate = 150;
  lockstep_ = std::make_unique<Lockstep>(spec, map_.graph, rec_, 0, [this] { return now_; });
  ClaimAndFly(7, {0, 1, 2});
  auto paths = std::make_shared<const ShortestPaths>(map_.graph);
  SearchConfig sc;
  sc.vanish_at_goal = false;
  SearchPolicy policy(paths, sc);
  int order_events = 0;
  for (uint64_t k = 0; k < 2; ++k) {
    ASSERT_TRUE(lockstep_->running());
    World world = MakeLifelongWorld(paths, RoomWorldConfig(spec), RoomLifelongConfig(spec, k));
    world.Reset(GenerateTask(map_.graph->NumNodes(), 3, 5, k));
    EXPECT_EQ(LifelongOf(lockstep_->world())->orders(), LifelongOf(world)->orders());
    wire::TranscriptHash local;
    while (lockstep_->running() && lockstep_->episode() == k) {
      std::vector<NodeId> joint(3);
      for (DroneId d = 0; d < 3; ++d) joint[d] = policy.Act(Observe(lockstep_->world(), d));
      const size_t before = rec_.steps.size();
      for (DroneId d = 0; d < 3 && rec_.steps.size() == before; ++d) {  // this step only
        if (lockstep_->Awaiting(d)) {
          ASSERT_TRUE(Act(7, d, joint[d]).ok());
        }
      }
      // Every drone idle: nobody to wait for (one step per iteration, as the world below).
      if (rec_.steps.size() == before && lockstep_->running() && rec_.idle_step) {
        rec_.idle_step = false;
        lockstep_->StepIfNobodyWaits(rec_.idle_episode, rec_.idle_at);
      }
      ASSERT_EQ(rec_.steps.size(), before + 1);
      local.Add(world.Step(joint));
      if (lockstep_->episode() == k && lockstep_->running()) {
        ASSERT_EQ(lockstep_->world().step(), world.step());
        for (DroneId d = 0; d < 3; ++d) {
          ASSERT_EQ(lockstep_->world().drones()[d].pos, world.drones()[d].pos)
              << "step " << world.step() << " drone " << d;
        }
        EXPECT_EQ(LifelongOf(lockstep_->world())->events(), LifelongOf(world)->events())
            << "step " << world.step();
        const wire::Envelope m = wire::StepResultMessage(
            "l", k, rec_.steps.back().result, {}, rec_.steps.back().applied, lockstep_->world());
        order_events += m.step_result().order_events_size();
        EXPECT_EQ(m.step_result().order_events_size(),
                  static_cast<int>(LifelongOf(world)->events().size()));
        for (DroneId d = 0; d < 3; ++d) {
          EXPECT_EQ(m.step_result().drones(d).order(), LifelongOf(world)->order_of(d));
        }
      }
    }
    ASSERT_EQ(rec_.ends.size(), k + 1);
    EXPECT_FALSE(rec_.ends[k].second);
    EXPECT_EQ(rec_.hashes[k], local.value()) << "episode " << k;
    EXPECT_TRUE(world.truncated());  // the horizon ended it, not idleness
    EXPECT_GT(LifelongOf(world)->stats().delivered, 0) << "episode " << k;
    if (k == 0) {
      ASSERT_TRUE(rec_.next_episode);
      lockstep_->MaybeStartEpisode();
    }
  }
  EXPECT_GT(order_events, 4);
  EXPECT_EQ(rec_.finished, 2u);
}

}  // namespace
}  // namespace skylane::server
