#include "room_environment.h"

#include <utility>

#include "common/core/rules.h"
#include "common/core/task.h"

namespace skylane {
namespace {

// Releases the lock for its lifetime (also when what runs meanwhile throws).
class Unlocked {
 public:
  explicit Unlocked(std::unique_lock<std::mutex>* lock) : lock_(lock) {
    if (lock_) lock_->unlock();
  }
  ~Unlocked() {
    if (lock_) lock_->lock();
  }
  Unlocked(const Unlocked&) = delete;
  Unlocked& operator=(const Unlocked&) = delete;

 private:
  std::unique_lock<std::mutex>* lock_;
};

}  // namespace

RoomEnvironment::RoomEnvironment(client::Client* client, int nodes, int drones,
                                 std::chrono::milliseconds step_timeout, std::string search_rule)
    : net_(client, 0, step_timeout, std::move(search_rule)), nodes_(nodes), num_drones_(drones) {
  // After NetworkEnvironment's own handler: a drone without a controller ends the room's use.
  auto inner = client->on_step_result;
  client->on_step_result = [this, inner](const wire::StepResult& r) {
    for (const wire::Event& e : r.events()) {
      // Only in our episodes: a room joined mid-way reports the drone another learner left.
      if (e.type() == wire::EVENT_UNCONTROLLED && lost_.empty() && flying_ &&
          r.episode() == net_.episode()) {
        lost_ = "drone " + std::to_string(e.drone()) + " has no controller (episode " +
                std::to_string(r.episode()) + ", step " + std::to_string(r.step()) +
                "): its skylane-drone left or was evicted";
      }
    }
    if (inner) inner(r);
    // The room has moved past the learner's episode: its drone is no longer the learner's
    // (evicted), and that episode's next observation will never come. Thrown through the
    // client's wait (the room is dropped and its client closed).
    if (flying_ && !net_.done() && r.episode() > net_.episode()) {
      throw RoomLost(
          "the room went on to episode " + std::to_string(r.episode()) +
          " during the learner's episode " + std::to_string(net_.episode()) +
          (lost_.empty() ? std::string(": the learner's drone was released") : ": " + lost_));
    }
  };
  auto inner_error = client->on_error;
  client->on_error = [this, inner_error](const wire::Error& e) {
    if (e.code() == wire::EVICTED && lost_.empty()) {
      lost_ = "the server evicted the learner's drone (EVICTED: " + e.message() + ")";
    }
    if (inner_error) inner_error(e);
  };
}

void RoomEnvironment::ThrowIfLost() const {
  if (!lost_.empty()) throw RoomLost(lost_);
}

Task RoomEnvironment::Prepare(uint64_t seed, const std::vector<bool>& controlled) {
  prepared_.reset();
  flying_ = false;
  while (true) {
    const uint64_t e = net_.WaitForNextEpisode();
    const Task task = GenerateTask(nodes_, num_drones_, seed, e);
    if (net_.KnowsTask(e)) {
      net_.Reset(task, controlled);
      prepared_ = task;
      flying_ = true;
      return task;
    }
    // Joined mid-episode: drone 0 waits (or flies on along its edge) until the episode ends.
    net_.Reset(task, controlled);  // the start was not seen: nothing to check it against
    FlyOut();
  }
}

void RoomEnvironment::FlyOut() {
  while (!net_.done()) {
    std::vector<NodeId> actions(num_drones_, kNoNode);
    actions[0] = IdleAction(net_.drones()[0]);
    net_.Step(actions);
  }
}

void RoomEnvironment::Skip() {
  if (!prepared_) return;
  prepared_.reset();
  flying_ = false;
  FlyOut();
}

void RoomEnvironment::Reset(const Task& task, const std::vector<bool>& controlled) {
  ThrowIfLost();
  if (prepared_ && *prepared_ == task) {
    prepared_.reset();
    return;
  }
  prepared_.reset();
  Unlocked unlocked(lock_);
  net_.Reset(task, controlled);
  flying_ = true;
}

StepResult RoomEnvironment::Step(const std::vector<NodeId>& actions) {
  StepResult r;
  {
    Unlocked unlocked(lock_);
    r = net_.Step(actions);
  }
  ThrowIfLost();
  return r;
}

void RoomEnvironment::SetOthersPolicy(const std::string& format, const std::string& bytes,
                                      int version) {
  net_.SetOthersPolicy(format, bytes, version);
}

}  // namespace skylane
