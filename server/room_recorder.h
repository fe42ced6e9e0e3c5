// Records a room's episodes into a replay file (a room's "record" in the server config): the
// room's observer hook, writing skylane.replay.v1 lines as the room steps.
#pragma once

#include <string>
#include <vector>

#include "common/replay/replay_writer.h"
#include "server/room_observer.h"

namespace skylane::server {

class RoomRecorder : public RoomObserver {
 public:
  // Opens (truncates) `path` and writes the header of `room`; throws naming the file. Records
  // from the next episode start, `max_episodes` of them (0 = until the room closes).
  RoomRecorder(const Room& room, const std::string& path, int max_episodes = 0);
  int episodes() const { return writer_.episodes(); }
  bool done() const { return closed_; }

  void OnRoomEpisodeStart(const Room& room, uint64_t episode, const Task& task) override;
  void OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                  const StepResult& result) override;
  void OnRoomEpisodeEnd(const Room& room, uint64_t episode, bool aborted) override;
  void OnRoomClosed(const Room& room, const std::string& reason) override;

 private:
  ReplayWriter writer_;
  int max_episodes_ = 0;
  bool open_ = false;
  bool closed_ = false;
};

}  // namespace skylane::server
