// Writes a skylane.replay.v1 file (JSON lines) while episodes run: a header, then per episode a
// start line, one line per step and an end line.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/replay/replay.h"

namespace skylane {

class ReplayWriter {
 public:
  // Opens (truncates) `path` and writes the header (graph and world from `header`); throws
  // std::runtime_error naming the file when it cannot be written, std::invalid_argument (before
  // opening it) when header.rules contradicts header.world.rules. Skylane and DRP worlds both.
  ReplayWriter(const std::string& path, const ReplayHeader& header);
  void BeginEpisode(int64_t episode, const Task& task);
  // The same from a world just reset (lifelong worlds record their orders).
  void BeginEpisode(int64_t episode, const World& world);
  // After world.Step(actions) returned `result`.
  void Step(const World& world, const std::vector<NodeId>& actions, const StepResult& result);
  // `aborted`: cut before the world was done.
  void EndEpisode(const World& world, bool aborted = false);
  void Close();
  int episodes() const { return episodes_; }
  uint64_t bytes() const { return bytes_; }  // written so far, header included

 private:
  void Write(const std::string& line);
  void Check();
  std::string path_;
  std::ofstream out_;
  int episodes_ = 0;
  uint64_t bytes_ = 0;
};

}  // namespace skylane
