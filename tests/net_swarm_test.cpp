// Swarm observations (protocol minor 4): frames and deltas decode to the world's states, a gap is
// detected and resynchronised, legal-action lists equal the per-drone masks, the lockstep marks
// each step (the last one too), and over loopback the old (per drone) and new (swarm) message
// paths fly the same episodes with the same observations, for every room type, next to a client
// announcing minor 3.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "client/client.h"
#include "common/core/rules.h"
#include "common/core/task.h"
#include "common/maps/map_file.h"
#include "net_test_support.h"
#include "proto/messages.h"
#include "proto/swarm.h"
#include "proto/wire.h"
#include "server/lockstep.h"
#include "server/server.h"

namespace skylane {
namespace {

using nettest::Options;

// ---------------------------------------------------------------- frames, deltas, gaps

wire::SwarmObservation Parse(const wire::Frame& frame) {
  wire::Envelope env;
  EXPECT_TRUE(env.ParseFromArray(frame->data() + kFrameHeaderSize,
                                 static_cast<int>(frame->size() - kFrameHeaderSize)));
  EXPECT_TRUE(env.has_swarm_observation());
  return env.swarm_observation();
}

bool SameStates(const std::vector<DroneState>& a, const std::vector<DroneState>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!(a[i].pos == b[i].pos) || a[i].status != b[i].status || a[i].start != b[i].start ||
        a[i].goal != b[i].goal || a[i].cost != b[i].cost) {
      return false;
    }
  }
  return true;
}

// A seeded world of search drones stepped in process; `Step` returns false when done.
struct Flight {
  Map map;
  std::shared_ptr<ShortestPaths> paths;
  World world;
  std::vector<std::unique_ptr<SearchPolicy>> policies;
  explicit Flight(const std::string& name, int drones, uint64_t seed, CollisionMode mode)
      : map(LoadMap(ResolveMapPath(name))),
        paths(std::make_shared<ShortestPaths>(map.graph)),
        world(map.graph,
              WorldConfig{.vanish_at_goal = false, .on_collision = mode, .max_steps = 200}) {
    world.Reset(GenerateTask(map.graph->NumNodes(), drones, seed, 0));
    for (int i = 0; i < drones; ++i) policies.push_back(std::make_unique<SearchPolicy>(paths));
  }
  bool Step() {
    if (world.done()) return false;
    std::vector<NodeId> actions(world.NumDrones());
    for (DroneId d = 0; d < world.NumDrones(); ++d) {
      actions[d] = world.drones()[d].Active() ? policies[d]->Act(Observe(world, d)) : kNoNode;
    }
    world.Step(actions);
    return true;
  }
};

TEST(SwarmFrames, DeltasRebuildEveryStepAndAreSmallerThanTheSwarm) {
  Flight f("aoba43", 12, 9, CollisionMode::kRemoveDrones);
  const std::vector<bool> controlled(12, true);
  wire::SwarmFrames frames;
  wire::SwarmCursor cursor;
  cursor.mode = wire::OBSERVE_SWARM_DELTAS;
  wire::SwarmState state;
  int deltas = 0, full = 0, listed = 0, steps = 0;
  do {
    frames.Update("r", 0, f.world.step(), true, f.world, controlled);
    const auto frame = Parse(frames.Make(cursor, {}));
    EXPECT_EQ(frame.seq(), cursor.seq);
    ASSERT_EQ(state.Apply(frame), wire::SwarmState::Result::kApplied) << "step " << steps;
    ASSERT_TRUE(SameStates(state.drones(), f.world.drones())) << "step " << f.world.step();
    if (frame.full()) {
      ++full;
      EXPECT_EQ(frame.drones_size(), 12);
    } else {
      ++deltas;
      EXPECT_EQ(frame.base_seq(), frame.seq() - 1);
      listed += frame.drones_size();
    }
    ++steps;
  } while (f.Step());
  ASSERT_GT(steps, 10);
  EXPECT_EQ(full, 1 + (steps - 1) / wire::kSwarmFullEvery);  // the first, then periodic ones
  EXPECT_EQ(deltas, steps - full);
  EXPECT_LT(listed, deltas * 12 / 2) << "a delta lists fewer than half the drones on average";
}

TEST(SwarmFrames, PeriodicFullFrames) {
  Flight f("aoba43", 4, 3, CollisionMode::kRemoveDrones);
  wire::SwarmFrames frames;
  wire::SwarmCursor cursor;
  cursor.mode = wire::OBSERVE_SWARM_DELTAS;
  std::vector<uint64_t> full_seqs;
  for (int step = 0; step < 2 * wire::kSwarmFullEvery + 1; ++step) {
    // The world need not move: the same views every step are an empty delta.
    frames.Update("r", 0, step, true, f.world, std::vector<bool>(4, true));
    const auto frame = Parse(frames.Make(cursor, {}));
    if (frame.full()) full_seqs.push_back(frame.seq());
    if (!frame.full() && f.world.drones()[0].status != DroneStatus::kActive) {
      EXPECT_EQ(frame.drones_size(), 0);
    }
  }
  const uint64_t k = wire::kSwarmFullEvery;
  EXPECT_EQ(full_seqs, (std::vector<uint64_t>{1, 1 + k, 1 + 2 * k}));
}

TEST(SwarmState, AGapIsDetectedAndAFullFrameResynchronises) {
  Flight f("aoba18", 4, 5, CollisionMode::kRemoveDrones);
  const std::vector<bool> controlled(4, true);
  wire::SwarmFrames frames;
  wire::SwarmCursor cursor;
  cursor.mode = wire::OBSERVE_SWARM_DELTAS;
  wire::SwarmState state;
  // A delta before any full frame is a gap.
  frames.Update("r", 0, 0, true, f.world, controlled);
  const auto first = Parse(frames.Make(cursor, {}));
  ASSERT_TRUE(f.Step());
  frames.Update("r", 0, 1, true, f.world, controlled);
  const auto second = Parse(frames.Make(cursor, {}));
  ASSERT_FALSE(second.full());
  EXPECT_EQ(state.Apply(second), wire::SwarmState::Result::kGap);
  EXPECT_EQ(state.Apply(first), wire::SwarmState::Result::kApplied);
  EXPECT_EQ(state.Apply(second), wire::SwarmState::Result::kApplied);
  // Frame 3 is lost: 4 does not follow 2, nor does 5 (the state is stale until a full frame).
  for (int step = 2; step <= 4; ++step) {
    ASSERT_TRUE(f.Step());
    frames.Update("r", 0, step, true, f.world, controlled);
    const auto frame = Parse(frames.Make(cursor, {}));
    ASSERT_FALSE(frame.full());
    if (step == 2) continue;  // lost
    EXPECT_EQ(state.Apply(frame), wire::SwarmState::Result::kGap) << "step " << step;
    EXPECT_FALSE(state.valid());
  }
  // The client's SwarmResync: the next frame is full and puts it right.
  cursor.resync = true;
  ASSERT_TRUE(f.Step());
  frames.Update("r", 0, 5, true, f.world, controlled);
  const auto full = Parse(frames.Make(cursor, {}));
  EXPECT_TRUE(full.full());
  EXPECT_EQ(full.base_seq(), 0u);
  EXPECT_EQ(state.Apply(full), wire::SwarmState::Result::kApplied);
  EXPECT_TRUE(SameStates(state.drones(), f.world.drones()));
  ASSERT_TRUE(f.Step());
  frames.Update("r", 0, 6, true, f.world, controlled);
  const auto after = Parse(frames.Make(cursor, {}));
  EXPECT_FALSE(after.full());
  EXPECT_EQ(state.Apply(after), wire::SwarmState::Result::kApplied);
  EXPECT_TRUE(SameStates(state.drones(), f.world.drones()));
  // A new episode is never a delta.
  frames.Update("r", 1, 0, true, f.world, controlled);
  EXPECT_TRUE(Parse(frames.Make(cursor, {})).full());
}

TEST(SwarmState, BadFramesAreRefused) {
  wire::SwarmObservation f;
  f.set_full(true);
  f.set_num_drones(2);
  f.add_drones()->set_drone(0);
  wire::SwarmState state;
  EXPECT_THROW(state.Apply(f), std::invalid_argument);  // 1 view for 2 drones
  f.add_drones()->set_drone(7);
  EXPECT_THROW(state.Apply(f), std::invalid_argument);  // drone out of range
}

TEST(SwarmViews, PredictionOnViewsAndStatesAgree) {
  for (const auto& s : {DroneState{Position{3, 4, 1, 3}, DroneStatus::kActive, 0, 5, 7},
                        DroneState{Position{3, 4, 2, 3}, DroneStatus::kActive, 0, 5, 7},
                        DroneState{Position{3, kNoNode, 0, 0}, DroneStatus::kActive, 0, 5, 7},
                        DroneState{Position{3, 4, 2, 3}, DroneStatus::kCrashed, 0, 5, 7},
                        DroneState{Position{5, kNoNode, 0, 0}, DroneStatus::kArrived, 0, 5, 7}}) {
    const wire::DroneView before = wire::ToWire(s, 2);
    const wire::DroneView predicted = wire::PredictView(before);
    EXPECT_TRUE(wire::SameView(predicted, wire::ToWire(wire::PredictState(s), 2)));
    EXPECT_TRUE(wire::IsPredicted(before, predicted));
    // Any other next view is not the predicted one.
    for (int change = 0; change < 5; ++change) {
      wire::DroneView other = predicted;
      switch (change) {
        case 0:
          other.set_cost(other.cost() + 1);
          break;
        case 1:
          other.set_node(other.node() + 1);
          break;
        case 2:
          other.set_progress(other.progress() + 1);
          break;
        case 3:
          other.set_goal(other.goal() + 1);
          break;
        case 4:
          other.set_uncontrolled(!other.uncontrolled());
          break;
      }
      EXPECT_FALSE(wire::IsPredicted(before, other)) << "change " << change;
    }
  }
}

TEST(SwarmViews, LegalListsAreTheObservationMasks) {
  Flight f("aoba18", 6, 2, CollisionMode::kRemoveDrones);
  std::vector<NodeId> legal;
  int checked = 0;
  for (int t = 0; t < 30 && f.Step(); ++t) {
    for (DroneId d = 0; d < f.world.NumDrones(); ++d) {
      if (!f.world.drones()[d].Active()) continue;
      const auto obs = wire::ObservationMessage("r", 0, f.world, d, std::vector<bool>(6, true));
      wire::LegalActionList(f.world, d, &legal);
      std::vector<NodeId> from_mask;
      for (int v = 0; v < obs.observation().action_mask_size(); ++v) {
        if (obs.observation().action_mask(v)) from_mask.push_back(v);
      }
      ASSERT_EQ(legal, from_mask) << "step " << t << " drone " << d;
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

// docs/PROTOCOL.md §4a's worked example: the shared bytes and the connection's make the frame,
// which decodes to the fields the page names.
TEST(SwarmWire, WorkedByteExample) {
  wire::SwarmObservation head;
  head.set_room("r");
  head.set_step(3);
  head.set_num_drones(2);
  wire::DroneView v;
  v.set_drone(1);
  v.set_kind(wire::ON_EDGE);
  v.set_node(2);
  v.set_next(5);
  v.set_progress(1);
  v.set_edge_steps(3);
  v.set_start(2);
  v.set_goal(5);
  v.set_cost(3);
  std::string shared = head.SerializeAsString();
  shared += static_cast<char>(0x42);
  shared += static_cast<char>(v.ByteSizeLong());
  shared += v.SerializeAsString();
  wire::SwarmObservation own;
  own.set_seq(4);
  own.set_base_seq(3);
  auto* a = own.add_acting();
  a->set_drone(0);
  for (int n : {0, 1, 3}) a->add_legal(n);
  std::string frame;
  wire::AppendSwarmFrame(&frame, shared, own.SerializeAsString());
  const std::vector<int> expected = {
      0x00, 0x00, 0x00, 0x29, 0xBA, 0x01, 0x26, 0x0A, 0x01, 0x72, 0x18, 0x03, 0x38, 0x02, 0x42,
      0x12, 0x08, 0x01, 0x10, 0x01, 0x18, 0x02, 0x20, 0x05, 0x28, 0x01, 0x30, 0x03, 0x40, 0x02,
      0x48, 0x05, 0x50, 0x03, 0x20, 0x04, 0x30, 0x03, 0x4A, 0x05, 0x12, 0x03, 0x00, 0x01, 0x03};
  ASSERT_EQ(frame.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(static_cast<unsigned char>(frame[i]), expected[i]) << "byte " << i;
  }
  wire::Envelope env;
  ASSERT_TRUE(env.ParseFromArray(frame.data() + 4, static_cast<int>(frame.size() - 4)));
  const auto& f = env.swarm_observation();
  EXPECT_EQ(f.room(), "r");
  EXPECT_EQ(f.step(), 3);
  EXPECT_EQ(f.seq(), 4u);
  EXPECT_EQ(f.base_seq(), 3u);
  EXPECT_FALSE(f.full());
  ASSERT_EQ(f.drones_size(), 1);
  EXPECT_TRUE(wire::SameView(f.drones(0), v));
  ASSERT_EQ(f.acting_size(), 1);
  EXPECT_EQ(std::vector<int>(f.acting(0).legal().begin(), f.acting(0).legal().end()),
            (std::vector<int>{0, 1, 3}));
  // The claim and the resync of the page.
  wire::Envelope claim;
  claim.mutable_claim_drones()->set_count(2);
  claim.mutable_claim_drones()->set_observations(wire::OBSERVE_SWARM_DELTAS);
  EXPECT_EQ(claim.SerializeAsString(), std::string("\x52\x04\x10\x02\x18\x02", 6));
  wire::Envelope resync;
  resync.mutable_swarm_resync();
  EXPECT_EQ(resync.SerializeAsString(), std::string("\xC2\x01\x00", 3));
}

// ---------------------------------------------------------------- the lockstep's step marks

struct Marks : server::LockstepListener {
  std::vector<std::string> log;
  void OnEpisodeStart(uint64_t, const Task&) override { log.push_back("start"); }
  void OnObservationDue(DroneId d, server::ParticipantId) override {
    log.push_back("due" + std::to_string(d));
  }
  void OnStepReady(server::ParticipantId only) override {
    log.push_back(only == server::kNobody ? "ready" : "ready-for-" + std::to_string(only));
  }
  void OnStepTimeout(DroneId, server::ParticipantId) override {}
  void OnEvicted(server::ParticipantId, const std::vector<DroneId>&, int) override {}
  void OnStepResult(const StepResult&, const std::vector<wire::Event>&,
                    const std::vector<NodeId>&) override {
    log.push_back("result");
  }
  void OnEpisodeEnd(uint64_t, bool, uint64_t) override { log.push_back("end"); }
  void OnDeadlineSet() override {}
  void ScheduleIdleStep(uint64_t, int) override {}
  void ScheduleNextEpisode() override {}
  void OnFinished(uint64_t) override {}
};

TEST(SwarmLockstep, EveryStepIsMarkedReadyAfterItsObservationsAndTheLastBeforeTheEnd) {
  const Map map = LoadMap(ResolveMapPath("near-grid9"));
  RoomSpec spec;
  spec.name = "t";
  spec.num_drones = 2;
  spec.seed = 3;
  spec.max_steps = 3;  // truncated after 3 steps if nobody arrives first
  spec.step_timeout_ms = 100;
  Marks marks;
  server::Lockstep lock(spec, map.graph, marks);
  ASSERT_TRUE(lock.Claim(1, {0}, 0).ok());
  lock.StartFlying(1, {0});
  EXPECT_TRUE(marks.log.empty());  // the room is not full yet
  ASSERT_TRUE(lock.Claim(2, {1}, 0).ok());
  lock.StartFlying(2, {1});
  EXPECT_EQ(marks.log, (std::vector<std::string>{"start", "due0", "due1", "ready"}));
  while (lock.running()) {
    marks.log.clear();
    const World& w = lock.world();
    for (DroneId d = 0; d < 2; ++d) {
      if (lock.Awaiting(d))
        lock.Act(lock.owner(d), d, lock.episode(), w.step(), w.drones()[d].pos.node);
    }
  }
  // The last step: its result, the ready mark of the final state, then the end.
  ASSERT_GE(marks.log.size(), 3u);
  EXPECT_EQ(marks.log[marks.log.size() - 3], "result");
  EXPECT_EQ(marks.log[marks.log.size() - 2], "ready");
  EXPECT_EQ(marks.log.back(), "end");
  // A claim joining a running step is marked for the claimer alone.
  Marks join;
  server::Lockstep lock2(spec, map.graph, join);
  ASSERT_TRUE(lock2.Claim(1, {0, 1}, 0).ok());
  lock2.StartFlying(1, {0, 1});
  lock2.Release(1, {1});
  join.log.clear();
  ASSERT_TRUE(lock2.Claim(5, {1}, 0).ok());
  lock2.StartFlying(5, {1});
  EXPECT_EQ(join.log, (std::vector<std::string>{"due1", "ready-for-5"}));
}

// ---------------------------------------------------------------- over loopback

// What a client saw: every observation (drone, step, states, legal actions) and every episode's
// transcript hash and actions.
struct Seen {
  std::vector<std::string> observations;
  std::vector<uint64_t> hashes;
  std::vector<std::vector<NodeId>> actions;
  std::vector<std::vector<wire::DroneView>> result_drones;
  uint64_t swarm_frames = 0;
  uint64_t gaps = 0;
  bool operator==(const Seen& o) const {
    return observations == o.observations && hashes == o.hashes && actions == o.actions;
  }
};

std::string Describe(const client::DroneObservation& o) {
  std::string s = std::to_string(o.episode) + "/" + std::to_string(o.step) + " d" +
                  std::to_string(o.drone) + ":";
  for (const DroneState& d : o.drones) {
    s += " " + std::to_string(d.pos.node) + ">" + std::to_string(d.pos.next) + "@" +
         std::to_string(d.pos.progress) + "/" + std::to_string(d.pos.edge_steps) + "s" +
         std::to_string(static_cast<int>(d.status)) + "g" + std::to_string(d.goal) + "c" +
         std::to_string(d.cost);
  }
  s += " legal";
  for (NodeId v : o.legal) s += " " + std::to_string(v);
  int flags = 0;
  for (bool b : o.action_mask) flags += b;
  s += " mask " + std::to_string(o.action_mask.size()) + "/" + std::to_string(flags);
  s += " unc" + std::to_string(o.uncontrolled.size());
  return s;
}

// Flies every drone of `room` (claimed by one client announcing `minor`, in `mode`) with the
// search module for `episodes` episodes.
Seen FlyRoom(uint16_t port, const std::string& room, int drones, int episodes, uint32_t minor,
             wire::ObservationMode mode) {
  client::ClientOptions o = Options("flier");
  o.protocol_minor = minor;
  o.observations = mode;
  client::Client c(o);
  c.Connect("127.0.0.1", port);
  const auto handle = c.Join(room);
  Seen seen;
  int ended = 0;
  c.on_step_result = [&](const wire::StepResult& r) {
    seen.actions.emplace_back(r.actions().begin(), r.actions().end());
    seen.result_drones.emplace_back(r.drones().begin(), r.drones().end());
  };
  c.on_episode_end = [&](const wire::EpisodeEnd& e) {
    seen.hashes.push_back(e.transcript_hash());
    ++ended;
  };
  c.Claim(drones);
  SearchConfig sc;
  sc.vanish_at_goal = handle.info.config().vanish_at_goal();
  SearchPolicy policy(std::make_shared<ShortestPaths>(handle.graph), sc);
  while (ended < episodes) {
    auto obs = c.NextObservation();
    if (!obs) break;
    if (ended >= episodes) break;
    seen.observations.push_back(Describe(*obs));
    c.Act(*obs, policy.Act(obs->view()));
  }
  seen.swarm_frames = c.swarm_frames();
  seen.gaps = c.swarm_gaps();
  c.Goodbye();
  return seen;
}

void ExpectPathsAgree(const server::RoomSpec& spec, int episodes) {
  // A fresh server per run: the same seeded episodes each time.
  std::map<std::string, Seen> runs;
  const std::vector<std::pair<std::string, std::pair<uint32_t, wire::ObservationMode>>> paths = {
      {"minor 3", {3, wire::OBSERVE_SWARM_DELTAS}},  // announces 1.3: per-drone observations
      {"per drone", {wire::kProtocolMinor, wire::OBSERVE_PER_DRONE}},
      {"swarm", {wire::kProtocolMinor, wire::OBSERVE_SWARM}},
      {"swarm deltas", {wire::kProtocolMinor, wire::OBSERVE_SWARM_DELTAS}}};
  for (const auto& [label, p] : paths) {
    nettest::TestServer server(nettest::Config({spec}));
    runs[label] = FlyRoom(server.port(), spec.name, spec.num_drones, episodes, p.first, p.second);
  }
  const Seen& old = runs["minor 3"];
  ASSERT_EQ(old.hashes.size(), static_cast<std::size_t>(episodes));
  ASSERT_GT(old.observations.size(), 20u);
  EXPECT_EQ(old.swarm_frames, 0u);
  EXPECT_EQ(runs["per drone"].swarm_frames, 0u);
  for (const auto& label : {"per drone", "swarm", "swarm deltas"}) {
    const Seen& s = runs[label];
    EXPECT_EQ(s.hashes, old.hashes) << label;
    EXPECT_EQ(s.actions, old.actions) << label;
    ASSERT_EQ(s.observations.size(), old.observations.size()) << label;
    for (std::size_t i = 0; i < s.observations.size(); ++i) {
      ASSERT_EQ(s.observations[i], old.observations[i]) << label << " observation " << i;
    }
    // on_step_result gets the drones back, as an old client reads them.
    ASSERT_EQ(s.result_drones.size(), old.result_drones.size()) << label;
    for (std::size_t t = 0; t < s.result_drones.size(); ++t) {
      ASSERT_EQ(s.result_drones[t].size(), old.result_drones[t].size()) << label << " " << t;
      for (std::size_t i = 0; i < s.result_drones[t].size(); ++i) {
        ASSERT_TRUE(wire::SameView(s.result_drones[t][i], old.result_drones[t][i]))
            << label << " result " << t << " drone " << i;
      }
    }
    EXPECT_EQ(s.gaps, 0u) << label;
  }
  // One frame per step, one of each episode's final state, and the next episode's first.
  EXPECT_EQ(runs["swarm deltas"].swarm_frames, old.actions.size() + episodes + 1);
}

TEST(SwarmNet, OneShotRoomSamePathsAsMinor3) {
  auto spec = nettest::Room("t", 3, 3000, 80);
  spec.seed = 2024;
  ExpectPathsAgree(spec, 6);
}

TEST(SwarmNet, ParkAtGoalRemoveDronesRoadMapSamePaths) {
  auto spec = nettest::Room("t2", 4, 3000, 300);
  spec.map = "aoba18";
  spec.seed = 5;
  spec.vanish_at_goal = false;
  spec.on_collision = CollisionMode::kRemoveDrones;
  ExpectPathsAgree(spec, 4);
}

TEST(SwarmNet, LifelongRoomSamePaths) {
  auto spec = nettest::Room("l", 3, 3000, 80);
  spec.lifelong = true;
  spec.order_rate = 150;
  ExpectPathsAgree(spec, 2);
}

TEST(SwarmNet, DrpRoomSamePaths) {
  auto spec = nettest::Room("d", 2, 3000, 0);
  spec.map = "map_3x3";
  spec.rules = RuleSetKind::kDrp;
  spec.drp_collision = DrpCollision::kBounceback;
  ExpectPathsAgree(spec, 3);
}

// Raw: a client that loses a delta asks for a full frame, gets it at once (same step, its drones
// to act again) and flies on; SwarmResync from a per-drone client is refused.
TEST(SwarmNet, ALostDeltaIsResynchronisedAtOnce) {
  nettest::TestServer server(nettest::Config({nettest::Room("r", 2, 3000, 60)}));
  client::Client c(Options("raw"));
  c.Connect("127.0.0.1", server.port());
  EXPECT_GE(c.welcome().protocol_minor(), 4u);  // swarm frames are minor 4
  c.Join("r");
  wire::Envelope claim;
  claim.mutable_claim_drones()->set_count(2);
  claim.mutable_claim_drones()->set_observations(wire::OBSERVE_SWARM_DELTAS);
  c.Send(claim);
  wire::SwarmState state;
  bool dropped = false, resynced = false;
  int lean_results = 0, steps_flown = 0;
  auto next_frame = [&]() -> std::optional<wire::SwarmObservation> {
    while (true) {
      auto env = c.Receive(std::chrono::milliseconds(5000));
      if (!env) return std::nullopt;
      EXPECT_FALSE(env->has_observation()) << "per-drone observation in swarm mode";
      EXPECT_FALSE(env->has_error()) << env->error().message();
      if (env->has_step_result()) {
        EXPECT_TRUE(env->step_result().swarm());
        EXPECT_EQ(env->step_result().drones_size(), 0);
        ++lean_results;
      }
      if (env->has_swarm_observation()) return env->swarm_observation();
    }
  };
  while (steps_flown < 12) {
    auto frame = next_frame();
    ASSERT_TRUE(frame.has_value());
    // Frame of step 3 "lost": not applied (its legal actions still answer the step, so the
    // room goes on without a timeout); the next delta has no base.
    const bool lose = !dropped && !frame->full() && frame->step() >= 3;
    dropped = dropped || lose;
    const auto applied = lose ? wire::SwarmState::Result::kApplied : state.Apply(*frame);
    if (applied == wire::SwarmState::Result::kGap) {
      ASSERT_TRUE(dropped);
      wire::Envelope resync;
      resync.mutable_swarm_resync();
      c.Send(resync);
      auto full = next_frame();
      ASSERT_TRUE(full.has_value());
      EXPECT_TRUE(full->full());
      EXPECT_EQ(full->step(), frame->step()) << "answered within the step";
      EXPECT_EQ(full->seq(), frame->seq() + 1);
      EXPECT_EQ(full->acting_size(), frame->acting_size());
      ASSERT_EQ(state.Apply(*full), wire::SwarmState::Result::kApplied);
      frame = full;
      resynced = true;
    }
    for (const auto& a : frame->acting()) {
      wire::Envelope act;
      act.mutable_action()->set_episode(frame->episode());
      act.mutable_action()->set_step(frame->step());
      act.mutable_action()->set_drone(a.drone());
      ASSERT_GT(a.legal_size(), 0);
      act.mutable_action()->set_target(a.legal(a.legal_size() - 1));
      c.Send(act);
    }
    ++steps_flown;
  }
  EXPECT_TRUE(resynced);
  EXPECT_GT(lean_results, 5);
  c.Goodbye();

  client::Client old(Options("old"));
  old.Connect("127.0.0.1", server.port());
  old.Join("r");
  wire::Envelope resync;
  resync.mutable_swarm_resync();
  old.Send(resync);
  const auto error = nettest::AwaitError(old);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::UNEXPECTED_MESSAGE);
  old.Goodbye();
}

// A swarm client and a minor-3 client in one room: each is served its own messages.
TEST(SwarmNet, MixedRoomServesEachClientItsMessages) {
  nettest::TestServer server(nettest::Config({nettest::Room("m", 2, 3000, 40)}));
  int done_old = 0;
  uint64_t old_frames = 1;
  std::thread t([&] {
    client::ClientOptions o = Options("old");
    o.protocol_minor = 3;
    client::Client c(o);
    c.Connect("127.0.0.1", server.port());
    const auto room = c.Join("m");
    c.ClaimIds({0});
    done_old = nettest::Fly(c, room, 3);
    old_frames = c.swarm_frames();
    c.Goodbye();
  });
  client::Client c(Options("new"));
  c.Connect("127.0.0.1", server.port());
  const auto room = c.Join("m");
  c.ClaimIds({1});
  const int done_new = nettest::Fly(c, room, 3);
  EXPECT_GT(c.swarm_frames(), 0u);
  c.Goodbye();
  t.join();
  EXPECT_EQ(done_new, 3);
  EXPECT_EQ(done_old, 3);
  EXPECT_EQ(old_frames, 0u);
}

// A claim joining a running step: the claimer gets a fresh full frame at once (its drone no
// longer uncontrolled), the other client's deltas stay consistent, and both see the same swarm at
// every step they share.
TEST(SwarmNet, AClaimMidStepGetsAFreshFullFrame) {
  nettest::TestServer server(nettest::Config({nettest::Room("j", 2, 3000, 60)}));
  client::Client a(Options("a"));
  a.Connect("127.0.0.1", server.port());
  const auto room = a.Join("j");
  a.Claim(2);
  // Fly two steps with both drones (waiting), then release drone 1 mid-step.
  std::optional<client::DroneObservation> pending;
  for (int i = 0; i < 10; ++i) {
    auto obs = a.NextObservation();
    ASSERT_TRUE(obs.has_value());
    if (obs->drone == 1 && obs->step == 2) {
      pending = obs;
      break;
    }
    a.Act(*obs, obs->drones[obs->drone].pos.node);
  }
  ASSERT_TRUE(pending.has_value());
  a.Flush();
  wire::Envelope release;
  release.mutable_release_drones()->add_drones(1);
  a.Send(release);
  client::Client b(Options("b"));
  b.Connect("127.0.0.1", server.port());
  b.Join("j");
  b.ClaimIds({1});
  auto joined = b.NextObservation();
  ASSERT_TRUE(joined.has_value());
  EXPECT_EQ(joined->drone, 1);
  // Releasing drone 1 let step 2 advance (drone 0 had acted); step 3 waits for drone 0.
  EXPECT_EQ(joined->step, pending->step + 1);
  EXPECT_TRUE(joined->uncontrolled.empty()) << "its own drone is controlled now";
  EXPECT_EQ(b.swarm_frames(), 1u);
  b.Act(*joined, joined->drones[1].pos.node);
  std::map<std::pair<uint64_t, int>, std::string> seen_a, seen_b;
  auto fly = [&](client::Client& c, DroneId mine,
                 std::map<std::pair<uint64_t, int>, std::string>* seen) {
    SearchPolicy policy(std::make_shared<ShortestPaths>(room.graph));
    int ended = 0;
    c.on_episode_end = [&](const wire::EpisodeEnd&) { ++ended; };
    while (ended < 2) {
      auto obs = c.NextObservation();
      if (!obs) break;
      EXPECT_EQ(obs->drone, mine);
      std::string states = Describe(*obs);
      (*seen)[{obs->episode, obs->step}] =
          states.substr(states.find(':'), states.find(" legal") - states.find(':'));
      c.Act(*obs, policy.Act(obs->view()));
    }
    c.on_episode_end = nullptr;
  };
  std::thread ta([&] { fly(a, 0, &seen_a); });
  fly(b, 1, &seen_b);
  ta.join();
  EXPECT_EQ(a.swarm_gaps(), 0u);
  EXPECT_EQ(b.swarm_gaps(), 0u);
  int shared = 0;
  for (const auto& [key, states] : seen_b) {
    auto it = seen_a.find(key);
    if (it == seen_a.end()) continue;
    EXPECT_EQ(states, it->second) << "episode " << key.first << " step " << key.second;
    ++shared;
  }
  EXPECT_GT(shared, 5);
  a.Goodbye();
  b.Goodbye();
}

}  // namespace
}  // namespace skylane
