#include "proto/swarm.h"

#include <algorithm>
#include <stdexcept>

#include "common/core/rules.h"
#include "common/drp/drp_rules.h"
#include "proto/frame_codec.h"
#include "proto/wire.h"

namespace skylane::wire {

namespace {

void AppendVarint(std::string* out, uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7F) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}

// Field 8 (drones) of SwarmObservation, length-delimited.
constexpr uint8_t kDronesTag = (8 << 3) | 2;
// Field 23 (swarm_observation) of Envelope, length-delimited: varint 186 = BA 01.
constexpr uint32_t kEnvelopeSwarmTag = (23 << 3) | 2;

void AppendView(std::string* out, const DroneView& v) {
  out->push_back(static_cast<char>(kDronesTag));
  AppendVarint(out, v.ByteSizeLong());
  v.AppendToString(out);
}

}  // namespace

void SwarmViews(const World& world, const std::vector<bool>& controlled, SwarmObservation* out) {
  out->clear_drones();
  out->clear_drp_obs();
  const auto& drones = world.drones();
  for (DroneId i = 0; i < world.NumDrones(); ++i) {
    DroneView* v = out->add_drones();
    ToWire(drones[i], i, v);
    if (i < static_cast<DroneId>(controlled.size()) && !controlled[i]) v->set_uncontrolled(true);
  }
  AddWorldExtras(world, out);
}

DroneView PredictView(const DroneView& before) {
  DroneView v = before;
  if (v.status() != STATUS_ACTIVE) return v;
  v.set_cost(v.cost() + 1);
  if (v.kind() == ON_EDGE) {
    v.set_progress(v.progress() + 1);
    if (v.progress() >= v.edge_steps()) {
      v.set_kind(AT_NODE);
      v.set_node(v.next());
      v.set_next(-1);
      v.set_progress(0);
      v.set_edge_steps(0);
    }
  }
  return v;
}

DroneState PredictState(const DroneState& before) {
  DroneState s = before;
  if (!s.Active()) return s;
  ++s.cost;
  if (s.pos.OnEdge() && ++s.pos.progress >= s.pos.edge_steps) {
    s.pos = Position{s.pos.next, kNoNode, 0, 0};
  }
  return s;
}

namespace {

// The DRP one-hot position and current_goal (minor 5) of two views are equal.
bool SameDrpPlace(const DroneView& a, const DroneView& b) {
  if (a.drp_current_goal() != b.drp_current_goal() ||
      a.drp_hot_nodes_size() != b.drp_hot_nodes_size() ||
      a.drp_hot_values_size() != b.drp_hot_values_size()) {
    return false;
  }
  for (int k = 0; k < a.drp_hot_nodes_size(); ++k) {
    if (a.drp_hot_nodes(k) != b.drp_hot_nodes(k)) return false;
  }
  for (int k = 0; k < a.drp_hot_values_size(); ++k) {
    if (a.drp_hot_values(k) != b.drp_hot_values(k)) return false;
  }
  return true;
}

}  // namespace

bool SameView(const DroneView& a, const DroneView& b) {
  return a.drone() == b.drone() && a.kind() == b.kind() && a.node() == b.node() &&
         a.next() == b.next() && a.progress() == b.progress() && a.edge_steps() == b.edge_steps() &&
         a.status() == b.status() && a.start() == b.start() && a.goal() == b.goal() &&
         a.cost() == b.cost() && a.uncontrolled() == b.uncontrolled() && a.x() == b.x() &&
         a.y() == b.y() && a.drp_wait() == b.drp_wait() && a.drp_distance() == b.drp_distance() &&
         a.drp_done() == b.drp_done() && a.drp_start() == b.drp_start() &&
         a.drp_target() == b.drp_target() && a.order() == b.order() && SameDrpPlace(a, b);
}

bool IsPredicted(const DroneView& b, const DroneView& a) {
  // Everything but the moving parts must be equal.
  if (a.drone() != b.drone() || a.status() != b.status() || a.start() != b.start() ||
      a.goal() != b.goal() || a.uncontrolled() != b.uncontrolled() || a.x() != b.x() ||
      a.y() != b.y() || a.drp_wait() != b.drp_wait() || a.drp_distance() != b.drp_distance() ||
      a.drp_done() != b.drp_done() || a.drp_start() != b.drp_start() ||
      a.drp_target() != b.drp_target() || a.order() != b.order() || !SameDrpPlace(a, b)) {
    return false;
  }
  if (b.status() != STATUS_ACTIVE) {
    return a.kind() == b.kind() && a.node() == b.node() && a.next() == b.next() &&
           a.progress() == b.progress() && a.edge_steps() == b.edge_steps() && a.cost() == b.cost();
  }
  if (a.cost() != b.cost() + 1) return false;
  if (b.kind() != ON_EDGE) {
    return a.kind() == b.kind() && a.node() == b.node() && a.next() == b.next() &&
           a.progress() == b.progress() && a.edge_steps() == b.edge_steps();
  }
  if (b.progress() + 1 >= b.edge_steps()) {
    return a.kind() == AT_NODE && a.node() == b.next() && a.next() == -1 && a.progress() == 0 &&
           a.edge_steps() == 0;
  }
  return a.kind() == ON_EDGE && a.node() == b.node() && a.next() == b.next() &&
         a.progress() == b.progress() + 1 && a.edge_steps() == b.edge_steps();
}

void LegalActionList(const World& world, DroneId drone, std::vector<NodeId>* out) {
  if (DrpEpisodeOf(world) != nullptr) {
    LegalActions(world, drone, out);
  } else {
    LegalActions(world.graph(), world.drones()[drone], out);  // as the Observation's mask
  }
  std::sort(out->begin(), out->end());
  out->erase(std::unique(out->begin(), out->end()), out->end());
}

void AppendSwarmFrame(std::string* out, const std::string& shared, const std::string& own) {
  std::string envelope;
  envelope.reserve(shared.size() + own.size() + 8);
  AppendVarint(&envelope, kEnvelopeSwarmTag);
  AppendVarint(&envelope, shared.size() + own.size());
  envelope += shared;
  envelope += own;
  AppendFrame(*out, envelope);
}

void SwarmFrames::Update(const std::string& room, uint64_t episode, int step, bool deltas,
                         const World& world, const std::vector<bool>& controlled) {
  prev_valid_ = has_step_ && episode == episode_ && step == step_ + 1;
  std::swap(cur_, prev_);
  room_ = room;
  episode_ = episode;
  step_ = step;
  deltas_ = deltas;
  has_step_ = true;
  SwarmViews(world, controlled, &cur_);
  full_ready_ = delta_ready_ = false;
}

const std::string& SwarmFrames::FullBytes() {
  if (full_ready_) return full_bytes_;
  SwarmObservation head;
  head.set_room(room_);
  head.set_episode(episode_);
  head.set_step(step_);
  head.set_full(true);
  head.set_num_drones(cur_.drones_size());
  full_bytes_ = head.SerializeAsString();
  for (const DroneView& v : cur_.drones()) AppendView(&full_bytes_, v);
  if (cur_.drp_obs_size() > 0) {
    SwarmObservation obs;
    *obs.mutable_drp_obs() = cur_.drp_obs();
    obs.AppendToString(&full_bytes_);
  }
  full_ready_ = true;
  return full_bytes_;
}

const std::string& SwarmFrames::DeltaBytes() {
  if (delta_ready_) return delta_bytes_;
  SwarmObservation head;
  head.set_room(room_);
  head.set_episode(episode_);
  head.set_step(step_);
  head.set_num_drones(cur_.drones_size());
  delta_bytes_ = head.SerializeAsString();
  delta_count_ = 0;
  const int n = cur_.drones_size();
  for (int i = 0; i < n; ++i) {
    const DroneView& now = cur_.drones(i);
    if (i < prev_.drones_size() && IsPredicted(prev_.drones(i), now)) continue;
    AppendView(&delta_bytes_, now);
    ++delta_count_;
  }
  delta_ready_ = true;
  return delta_bytes_;
}

int SwarmFrames::delta_size() {
  if (!prev_valid_ || !deltas_) return cur_.drones_size();
  DeltaBytes();
  return delta_count_;
}

Frame SwarmFrames::Finish(SwarmCursor& cursor, const std::string& shared, bool full,
                          const std::vector<DroneActions>& acting) {
  SwarmObservation own;
  own.set_seq(++cursor.seq);
  if (!full) own.set_base_seq(cursor.seq - 1);
  for (const DroneActions& a : acting) *own.add_acting() = a;
  auto frame = std::make_shared<std::string>();
  AppendSwarmFrame(frame.get(), shared, own.SerializeAsString());
  return frame;
}

Frame SwarmFrames::Make(SwarmCursor& cursor, const std::vector<DroneActions>& acting) {
  if (!has_step_) throw std::logic_error("proto/swarm.cpp SwarmFrames::Make: no step yet");
  const bool delta = cursor.mode == OBSERVE_SWARM_DELTAS && deltas_ && prev_valid_ &&
                     !cursor.resync && cursor.has_base && cursor.episode == episode_ &&
                     cursor.step == step_ - 1 && cursor.since_full + 1 < kSwarmFullEvery;
  Frame frame = Finish(cursor, delta ? DeltaBytes() : FullBytes(), !delta, acting);
  cursor.has_base = true;
  cursor.episode = episode_;
  cursor.step = step_;
  cursor.since_full = delta ? cursor.since_full + 1 : 0;
  cursor.resync = false;
  return frame;
}

Frame SwarmFrames::MakeFresh(SwarmCursor& cursor, const std::string& room, uint64_t episode,
                             const World& world, const std::vector<bool>& controlled,
                             const std::vector<DroneActions>& acting) {
  SwarmObservation fresh;
  fresh.set_room(room);
  fresh.set_episode(episode);
  fresh.set_step(world.step());
  fresh.set_full(true);
  fresh.set_num_drones(world.NumDrones());
  SwarmViews(world, controlled, &fresh);
  Frame frame = Finish(cursor, fresh.SerializeAsString(), true, acting);
  cursor.has_base = false;  // not the room's views of this step: the next frame is full
  cursor.since_full = 0;
  cursor.resync = false;
  return frame;
}

SwarmState::Result SwarmState::Apply(const SwarmObservation& f) {
  if (!f.full()) {
    if (!valid_ || f.base_seq() != seq_ || f.episode() != episode_ ||
        f.num_drones() != static_cast<int>(drones_.size())) {
      valid_ = false;
      return Result::kGap;
    }
    for (DroneState& d : drones_) d = PredictState(d);
  } else {
    if (f.num_drones() < 0 || f.num_drones() != f.drones_size()) {
      throw std::invalid_argument("proto/swarm.cpp SwarmState::Apply: a full frame of " +
                                  std::to_string(f.drones_size()) + " views for num_drones " +
                                  std::to_string(f.num_drones()));
    }
    drones_.assign(f.num_drones(), DroneState{});
    uncontrolled_.assign(f.num_drones(), false);
    orders_.assign(f.num_drones(), 0);
  }
  for (const DroneView& v : f.drones()) {
    const int i = v.drone();
    if (i < 0 || i >= static_cast<int>(drones_.size())) {
      valid_ = false;
      throw std::invalid_argument("proto/swarm.cpp SwarmState::Apply: drone " + std::to_string(i) +
                                  " outside 0.." + std::to_string(drones_.size() - 1));
    }
    drones_[i] = FromWire(v);
    uncontrolled_[i] = v.uncontrolled();
    orders_[i] = v.order();
  }
  valid_ = true;
  seq_ = f.seq();
  episode_ = f.episode();
  step_ = f.step();
  return Result::kApplied;
}

}  // namespace skylane::wire
