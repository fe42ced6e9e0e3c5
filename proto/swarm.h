// Swarm observations (protocol minor 4): a step's views serialized once per room, the prediction
// a delta leaves out, the server's per-connection cursor and the client's state a delta applies to.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "proto/messages.h"
#include "skylane.pb.h"

namespace skylane::wire {

// A connection in OBSERVE_SWARM_DELTAS mode gets a full frame at least every this many frames.
constexpr int kSwarmFullEvery = 64;

// Every drone's view now, as an Observation shows it (DRP and lifelong fields, `uncontrolled`
// for the drones no client controls); `drp_obs` gets the DRP rooms' joint observation (else
// cleared).
void SwarmViews(const World& world, const std::vector<bool>& controlled, SwarmObservation* out);

// The view a delta assumes for a drone it leaves out (see SwarmObservation in skylane.proto).
DroneView PredictView(const DroneView& before);
// The same rule on a core state (what a client holds).
DroneState PredictState(const DroneState& before);
// Field by field (protobuf's own equality is reflection-slow).
bool SameView(const DroneView& a, const DroneView& b);
// SameView(PredictView(before), now) without building the prediction.
bool IsPredicted(const DroneView& before, const DroneView& now);

// The legal actions of `drone`: the ascending node ids Observation.action_mask would flag.
void LegalActionList(const World& world, DroneId drone, std::vector<NodeId>* out);

// What the server remembers of one connection's swarm stream.
struct SwarmCursor {
  ObservationMode mode = OBSERVE_PER_DRONE;
  uint64_t seq = 0;       // the last frame sent (0: none yet)
  bool has_base = false;  // the last frame holds the room's views of (episode, step)
  uint64_t episode = 0;
  int step = -1;
  int since_full = 0;             // deltas since the last full frame
  bool resync = false;            // the client asked for a full frame
  uint64_t answered_episode = 0;  // the step whose resync was answered at once
  int answered_step = -1;
  bool swarm() const { return mode != OBSERVE_PER_DRONE; }
};

// One room's swarm frames of the current step: the views serialized once (full and delta), each
// connection's frame completed with its own seq and legal actions. Socket-free.
class SwarmFrames {
 public:
  // The step's views (built by SwarmViews); the previous step's are kept for the delta.
  // `deltas` false (DRP rooms): every frame is full.
  void Update(const std::string& room, uint64_t episode, int step, bool deltas, const World& world,
              const std::vector<bool>& controlled);
  bool has_step() const { return has_step_; }
  uint64_t episode() const { return episode_; }
  int step() const { return step_; }
  // The frame of this step for one connection (full or delta as its cursor allows); advances
  // the cursor. `acting`: its drones that must act, ascending, with their legal actions.
  Frame Make(SwarmCursor& cursor, const std::vector<DroneActions>& acting);
  // A full frame of fresh views mid-step (a claim joining the step): the next frame is full.
  Frame MakeFresh(SwarmCursor& cursor, const std::string& room, uint64_t episode,
                  const World& world, const std::vector<bool>& controlled,
                  const std::vector<DroneActions>& acting);
  // How many drones the current delta lists (for tests and metrics).
  int delta_size();
  const SwarmObservation& views() const { return cur_; }

 private:
  const std::string& FullBytes();
  const std::string& DeltaBytes();
  Frame Finish(SwarmCursor& cursor, const std::string& shared, bool full,
               const std::vector<DroneActions>& acting);

  std::string room_;
  uint64_t episode_ = 0;
  int step_ = -1;
  bool has_step_ = false;
  bool deltas_ = true;
  bool prev_valid_ = false;  // prev_ holds (episode_, step_ - 1)
  SwarmObservation cur_, prev_;
  std::string full_bytes_, delta_bytes_;
  bool full_ready_ = false, delta_ready_ = false;
  int delta_count_ = 0;
};

// Appends the frame (4-byte length, Envelope{swarm_observation}) of a SwarmObservation whose
// serialization is `shared` followed by `own` (protobuf fields may come in any order).
void AppendSwarmFrame(std::string* out, const std::string& shared, const std::string& own);

// A client's copy of the swarm, kept current by full frames and deltas.
class SwarmState {
 public:
  enum class Result { kApplied, kGap };
  // Applies a frame. kGap: a delta that does not follow the last frame applied (or arrives
  // before any full frame); the state is stale until the next full frame.
  Result Apply(const SwarmObservation& frame);
  bool valid() const { return valid_; }
  uint64_t seq() const { return seq_; }
  uint64_t episode() const { return episode_; }
  int step() const { return step_; }
  const std::vector<DroneState>& drones() const { return drones_; }
  const std::vector<bool>& uncontrolled() const { return uncontrolled_; }
  const std::vector<int>& orders() const { return orders_; }
  // Drops the state (the next frame must be full).
  void Invalidate() { valid_ = false; }

 private:
  bool valid_ = false;
  uint64_t seq_ = 0;
  uint64_t episode_ = 0;
  int step_ = -1;
  std::vector<DroneState> drones_;
  std::vector<bool> uncontrolled_;
  std::vector<int> orders_;
};

}  // namespace skylane::wire
