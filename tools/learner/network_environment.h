// The networked TrainingEnvironment: the learner flies its drone in a skylane-server room, the
// other drones are skylane-drone processes, and round switches go out as policy updates.
#pragma once

#include <chrono>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "client/client.h"
#include "common/policy/search_policy.h"
#include "common/train/training_environment.h"

namespace skylane {

class NetworkEnvironment : public TrainingEnvironment {
 public:
  // `client` has joined the room and claimed drone `mine` (the learner's drone). Once the room's
  // first observation has come (the room starts when every drone is claimed, which may take any
  // time), a server silent for `step_timeout` while the learner waits (0 = for ever) makes Reset
  // and Step throw client::ClientError(kTimeout) naming the server and the deadline.
  // `search_rule` names the search module's rule sent with an empty policy update.
  NetworkEnvironment(client::Client* client, DroneId mine,
                     std::chrono::milliseconds step_timeout = std::chrono::milliseconds(0),
                     std::string search_rule = kDefaultSearchRuleName);

  // Waits for the room's next episode. Throws std::runtime_error when the room's task differs
  // from `task` (the room must be seeded like the learner, see docs/LEARNING.md) or when the
  // trainer wants to control any drone but `mine`.
  void Reset(const Task& task, const std::vector<bool>& controlled) override;
  std::span<const DroneState> drones() const override { return drones_; }
  int step() const override { return step_; }
  bool done() const override { return done_; }
  StepResult Step(const std::vector<NodeId>& actions) override;
  // Sends a policy update (empty bytes: the search module) that the server relays to the room.
  void SetOthersPolicy(const std::string& format, const std::string& bytes, int version) override;

  // Waits (as Reset does) for the first observation of an episode after the current one and
  // returns that episode's number without starting it; Reset then starts it.
  uint64_t WaitForNextEpisode();
  // The room's EpisodeStart of episode `e` has come (and is kept until that episode is reset).
  bool KnowsTask(uint64_t e) const { return tasks_.count(e) > 0; }
  uint64_t episode() const { return episode_; }
  const std::vector<wire::PolicyReport>& reports() const { return reports_; }

 private:
  bool Pump();  // one NextObservation; false when the room closed

  client::Client* client_;
  DroneId mine_;
  std::chrono::milliseconds step_timeout_;
  std::string search_rule_;
  bool heard_ = false;  // the room's first observation has come (the deadline applies)
  std::optional<client::DroneObservation> obs_;       // my drone, current episode
  std::optional<client::DroneObservation> next_obs_;  // my drone, next episode
  std::deque<wire::StepResult> results_;
  std::map<uint64_t, Task> tasks_;
  std::vector<DroneState> drones_;
  std::vector<wire::PolicyReport> reports_;
  uint64_t episode_ = 0;
  bool started_ = false;
  bool done_ = true;
  int step_ = 0;
};

}  // namespace skylane
