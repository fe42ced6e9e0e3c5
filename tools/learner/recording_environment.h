// The in-process training environment, recording every N-th training episode into a replay file
// (skylane-learner --record-every N); it flies exactly as the LocalEnvironment it wraps.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/replay/replay_writer.h"
#include "common/train/local_environment.h"
#include "common/train/training_environment.h"

namespace skylane {

class RecordingEnvironment : public TrainingEnvironment {
 public:
  // Episode `first_episode` is the next Reset (the trainer's episode counter when resuming).
  RecordingEnvironment(LocalEnvironment& inner, const std::string& path, const ReplayHeader& header,
                       int64_t every, int64_t first_episode);
  void Reset(const Task& task, const std::vector<bool>& controlled) override;
  std::span<const DroneState> drones() const override { return inner_.drones(); }
  int step() const override { return inner_.step(); }
  bool done() const override { return inner_.done(); }
  StepResult Step(const std::vector<NodeId>& actions) override;
  void SetOthersPolicy(const std::string& format, const std::string& bytes, int version) override {
    inner_.SetOthersPolicy(format, bytes, version);
  }
  int recorded() const { return writer_.episodes(); }
  void set_next_episode(int64_t episode) { next_episode_ = episode; }
  // Ends an open episode (one the trainer stopped before the world was done) and the file.
  void Close();

 private:
  void EndIfOpen();
  LocalEnvironment& inner_;
  ReplayWriter writer_;
  int64_t every_;
  int64_t next_episode_;
  bool open_ = false;
};

}  // namespace skylane
