// A room's observer hook: told of every episode start, step, episode end and closing, on the event
// loop, after the room has sent its own messages; it must never block (copy and return).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"

namespace skylane::server {

class Room;

class RoomObserver {
 public:
  virtual ~RoomObserver() = default;
  virtual void OnRoomEpisodeStart(const Room& room, uint64_t episode, const Task& task) = 0;
  // After the room's world stepped with the targets it applied.
  virtual void OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                          const StepResult& result) = 0;
  virtual void OnRoomEpisodeEnd(const Room& room, uint64_t episode, bool aborted) = 0;
  virtual void OnRoomClosed(const Room& room, const std::string& reason) = 0;
};

}  // namespace skylane::server
