#include "server/room_recorder.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "server/room.h"

namespace skylane::server {
namespace {

ReplayHeader HeaderOf(const Room& room) {
  ReplayHeader h;
  h.map = room.spec().map;
  SetHeaderWorld(room.configured_world(), &h);  // any thread: it never changes
  h.seed = room.spec().seed;
  h.policy = "room " + room.name();
  h.version = SKYLANE_VERSION;
  h.graph = room.map().graph;
  return h;
}

}  // namespace

RoomRecorder::RoomRecorder(const Room& room, const std::string& path, int max_episodes,
                           std::shared_ptr<std::atomic<uint64_t>> bytes_left)
    : writer_(path, HeaderOf(room)),
      max_episodes_(max_episodes),
      bytes_left_(std::move(bytes_left)) {
  Charge();
}

bool RoomRecorder::Charge() {
  if (!bytes_left_) return true;
  const uint64_t added = writer_.bytes() - charged_;
  charged_ = writer_.bytes();
  // Recorders of several rooms (strands) share the budget.
  uint64_t left = bytes_left_->load();
  while (!bytes_left_->compare_exchange_weak(left, left - std::min(added, left))) {
  }
  return added <= left && left - std::min(added, left) > 0;
}

void RoomRecorder::Finish(const Room& room) {
  out_of_budget_ = true;
  if (open_) writer_.EndEpisode(room.world(), /*aborted=*/true);
  open_ = false;
  closed_ = true;
  writer_.Close();
  Charge();
  spdlog::warn("room {}: recording stopped: the byte budget for recordings is spent", room.name());
}

void RoomRecorder::OnRoomEpisodeStart(const Room& room, uint64_t episode, const Task& task) {
  if (closed_) return;
  (void)task;  // the world is reset: its episode line carries a lifelong room's orders too
  writer_.BeginEpisode(static_cast<int64_t>(episode), room.world());
  open_ = true;
  if (!Charge()) Finish(room);
}

void RoomRecorder::OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                              const StepResult& result) {
  if (!open_) return;
  writer_.Step(room.world(), applied, result);
  if (!Charge()) Finish(room);
}

void RoomRecorder::OnRoomEpisodeEnd(const Room& room, uint64_t, bool aborted) {
  if (!open_) return;
  writer_.EndEpisode(room.world(), aborted);
  open_ = false;
  if (max_episodes_ > 0 && writer_.episodes() >= max_episodes_) {
    closed_ = true;
    writer_.Close();
  }
  if (!Charge() && !closed_) Finish(room);
}

void RoomRecorder::OnRoomClosed(const Room&, const std::string&) {
  if (closed_) return;
  closed_ = true;
  writer_.Close();
}

}  // namespace skylane::server
