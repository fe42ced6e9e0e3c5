#include "server/room_recorder.h"

#include "server/room.h"

namespace skylane::server {
namespace {

ReplayHeader HeaderOf(const Room& room) {
  ReplayHeader h;
  h.map = room.spec().map;
  h.world = room.world().config();
  h.seed = room.spec().seed;
  h.policy = "room " + room.name();
  h.version = SKYLANE_VERSION;
  h.graph = room.map().graph;
  return h;
}

}  // namespace

RoomRecorder::RoomRecorder(const Room& room, const std::string& path, int max_episodes)
    : writer_(path, HeaderOf(room)), max_episodes_(max_episodes) {}

void RoomRecorder::OnRoomEpisodeStart(const Room&, uint64_t episode, const Task& task) {
  if (closed_) return;
  writer_.BeginEpisode(static_cast<int64_t>(episode), task);
  open_ = true;
}

void RoomRecorder::OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                              const StepResult& result) {
  if (open_) writer_.Step(room.world(), applied, result);
}

void RoomRecorder::OnRoomEpisodeEnd(const Room& room, uint64_t, bool aborted) {
  if (!open_) return;
  writer_.EndEpisode(room.world(), aborted);
  open_ = false;
  if (max_episodes_ > 0 && writer_.episodes() >= max_episodes_) {
    closed_ = true;
    writer_.Close();
  }
}

void RoomRecorder::OnRoomClosed(const Room&, const std::string&) {
  if (closed_) return;
  closed_ = true;
  writer_.Close();
}

}  // namespace skylane::server
