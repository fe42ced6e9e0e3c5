#include "recording_environment.h"

namespace skylane {

RecordingEnvironment::RecordingEnvironment(LocalEnvironment& inner, const std::string& path,
                                           const ReplayHeader& header, int64_t every,
                                           int64_t first_episode)
    : inner_(inner), writer_(path, header), every_(every), next_episode_(first_episode) {}

void RecordingEnvironment::EndIfOpen() {
  if (!open_) return;
  writer_.EndEpisode(inner_.world(), /*aborted=*/!inner_.world().done());  // the trainer's limit
  open_ = false;
}

void RecordingEnvironment::Reset(const Task& task, const std::vector<bool>& controlled) {
  EndIfOpen();
  inner_.Reset(task, controlled);
  const int64_t episode = next_episode_++;
  if (every_ > 0 && episode % every_ == 0) {
    writer_.BeginEpisode(episode, task);
    open_ = true;
  }
}

StepResult RecordingEnvironment::Step(const std::vector<NodeId>& actions) {
  const StepResult r = inner_.Step(actions);
  if (open_) {
    writer_.Step(inner_.world(), inner_.last_joint_action(), r);
    if (inner_.done()) EndIfOpen();
  }
  return r;
}

void RecordingEnvironment::Close() {
  EndIfOpen();
  writer_.Close();
}

}  // namespace skylane
