// One room of a multi-room learner: a NetworkEnvironment whose waits release the trainer's lock,
// that can wait for its next episode ahead of the trainer, and that fails when a drone is lost.
#pragma once

#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "client/client.h"
#include "network_environment.h"

namespace skylane {

// Thrown when a room cannot go on: a drone of it has no controller any more (its skylane-drone
// left or was evicted).
class RoomLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RoomEnvironment : public TrainingEnvironment {
 public:
  // `client` has joined the room and claimed drone 0 (the learner's). `lock` is the trainer's,
  // held by the calling thread whenever the trainer calls in; it is released while the room is
  // waited for (Reset, Step) and held again before they return or throw.
  RoomEnvironment(client::Client* client, int nodes, int drones,
                  std::chrono::milliseconds step_timeout, std::string search_rule);
  void set_lock(std::unique_lock<std::mutex>* lock) { lock_ = lock; }

  // Called without the lock: waits for the room's next episode and returns its task,
  // GenerateTask(|V|, drones, seed, e) for the room's episode e (checked against the room's
  // EpisodeStart). An episode joined mid-way (its start not seen) is flown out first with drone 0
  // waiting, and the next one is taken. The trainer's next Reset with that task returns at once.
  Task Prepare(uint64_t seed, const std::vector<bool>& controlled);
  // Called without the lock: the prepared episode is not trained on; it is flown out with drone
  // 0 waiting (so that the server does not evict the learner meanwhile).
  void Skip();

  void Reset(const Task& task, const std::vector<bool>& controlled) override;
  std::span<const DroneState> drones() const override { return net_.drones(); }
  int step() const override { return net_.step(); }
  bool done() const override { return net_.done(); }
  // Throws RoomLost when the step's result says a drone had no controller.
  StepResult Step(const std::vector<NodeId>& actions) override;
  void SetOthersPolicy(const std::string& format, const std::string& bytes, int version) override;

  uint64_t episode() const { return net_.episode(); }
  const std::vector<wire::PolicyReport>& reports() const { return net_.reports(); }

 private:
  void ThrowIfLost() const;
  void FlyOut();  // the started episode to its end, drone 0 waiting

  NetworkEnvironment net_;
  int nodes_;
  int num_drones_;
  std::unique_lock<std::mutex>* lock_ = nullptr;
  std::optional<Task> prepared_;
  bool flying_ = false;  // an episode of ours runs (lost drones count from then on)
  std::string lost_;     // why the room cannot go on, once known
};

}  // namespace skylane
