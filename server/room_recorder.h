// Records a room's episodes into a replay file (a room's "record" in the server config, or a
// viewer's request): the room's observer hook, writing skylane.replay.v1 lines as the room steps.
// Made on any thread (the header needs only the room's configuration), then written on the room's
// strand; done() may be read from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/replay/replay_writer.h"
#include "server/room_observer.h"

namespace skylane::server {

class RoomRecorder : public RoomObserver {
 public:
  // Opens (truncates) `path` and writes the header of `room`; throws naming the file. Records
  // from the next episode start, `max_episodes` of them (0 = until the room closes).
  // `bytes_left`, when given, is a byte budget shared by several recorders: every line written
  // is charged to it, and once it is spent the running episode is ended as aborted and the file
  // closed (so the file stays a valid replay, at most one line past the budget).
  RoomRecorder(const Room& room, const std::string& path, int max_episodes = 0,
               std::shared_ptr<std::atomic<uint64_t>> bytes_left = nullptr);
  int episodes() const { return writer_.episodes(); }
  bool done() const { return closed_; }
  bool out_of_budget() const { return out_of_budget_; }
  uint64_t bytes() const { return writer_.bytes(); }

  void OnRoomEpisodeStart(const Room& room, uint64_t episode, const Task& task) override;
  void OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                  const StepResult& result) override;
  void OnRoomEpisodeEnd(const Room& room, uint64_t episode, bool aborted) override;
  void OnRoomClosed(const Room& room, const std::string& reason) override;

 private:
  // Charges what was written since the last call; false once the budget is spent.
  bool Charge();
  void Finish(const Room& room);

  ReplayWriter writer_;
  int max_episodes_ = 0;
  std::shared_ptr<std::atomic<uint64_t>> bytes_left_;
  uint64_t charged_ = 0;
  bool open_ = false;
  std::atomic<bool> closed_{false};
  bool out_of_budget_ = false;
};

}  // namespace skylane::server
