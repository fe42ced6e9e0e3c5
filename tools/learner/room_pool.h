// A learner fed by many rooms: N skylane-server rooms, round-robin over several servers, flown at
// once by one Trainer (one replay memory); each room has a thread that holds the trainer only
// while it computes, so a slow or dead room never stalls the others.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "client/client.h"
#include "common/train/trainer.h"
#include "room_environment.h"

namespace skylane::learner {

struct RoomPoolOptions {
  std::vector<std::string> servers;  // HOST:PORT, room k on servers[k % size]
  int rooms = 1;
  std::string prefix = "learner";  // room k is named PREFIX-k
  // What a room the learner creates gets (a room that exists is joined as it is).
  std::string map = "near-grid9";
  int drones = 3;
  uint64_t seed = 1;  // room k's seed: RoomSeed(seed, k)
  bool vanish_at_goal = true;
  int max_steps = 0;
  std::chrono::milliseconds step_timeout{30000};
  std::string search_rule;
};

// Room k's seed for rooms the learner creates: the run's seed for room 0 (so one room is the
// single-room run), a seed mixed from it and k for the others.
uint64_t RoomSeed(uint64_t run_seed, int k);

// What became of one room.
struct RoomReport {
  int index = 0;
  std::string name;
  std::string server;
  uint64_t seed = 0;
  bool created = false;       // the learner created it (otherwise joined)
  bool started = false;       // its first episode came
  int64_t episodes = 0;       // training episodes flown to their end in it
  int64_t skipped = 0;        // its episodes flown out untrained while a round's barrier held
  std::string dropped;        // why it was dropped, empty while it flies
  int64_t lost_episode = -1;  // the trainer's episode in flight when dropped (flown again)
  int policy_reports = 0;
  int policy_accepted = 0;
};

class RoomPool {
 public:
  explicit RoomPool(RoomPoolOptions options);
  ~RoomPool();
  RoomPool(const RoomPool&) = delete;
  RoomPool& operator=(const RoomPool&) = delete;

  // Connects to every room's server, joins the room or creates it, claims drone 0. A room that
  // cannot be opened is reported (logged, dropped); throws std::runtime_error when none opens or
  // when the rooms differ in map, drone count, vanish_at_goal or max_steps.
  void Open();
  // The first open room's configuration and graph (every room has the same).
  const wire::RoomConfig& config() const { return config_; }
  std::shared_ptr<const Graph> graph() const { return graph_; }
  // The environment to construct the Trainer with: SetOthersPolicy reaches every room (each room
  // sends it itself before its next episode); it flies no episode itself.
  TrainingEnvironment* broadcast() { return &broadcast_; }

  // Flies the trainer's remaining episodes over the open rooms, several at once. Episode indices
  // (their round and ε) are handed out in order as rooms ask for work; round r + 1 starts only
  // when round r's episodes have all ended (then `on_round_end(r)` runs, the trainer's counter at
  // r * E). A room that fails (its server gone or silent for the step timeout, a drone lost, the
  // room closed) is reported and dropped; its episode in flight is flown again by another room.
  // `on_episode(record, room, room_episode)` sees every episode as it ends. Returns true when
  // every episode ran, false when stopped (after the episodes in flight ended). Throws
  // std::runtime_error when every room was dropped. Every call into the trainer and every
  // callback run under one lock.
  bool Train(
      Trainer* trainer,
      const std::function<void(const EpisodeRecord&, const RoomReport&, uint64_t)>& on_episode,
      const std::function<void(int)>& on_round_end, const std::function<bool()>& stop);

  const std::vector<RoomReport>& reports() const { return reports_; }
  int alive() const;
  void Close(const std::string& reason);  // Goodbye to every room still open

 private:
  // Stores the policy; each room sends it before its next episode.
  class Broadcast : public TrainingEnvironment {
   public:
    explicit Broadcast(RoomPool* pool) : pool_(pool) {}
    void Reset(const Task&, const std::vector<bool>&) override;
    std::span<const DroneState> drones() const override { return {}; }
    int step() const override { return 0; }
    bool done() const override { return true; }
    StepResult Step(const std::vector<NodeId>&) override;
    void SetOthersPolicy(const std::string& format, const std::string& bytes, int version) override;

   private:
    RoomPool* pool_;
  };
  struct Room {
    std::unique_ptr<client::Client> client;
    std::unique_ptr<RoomEnvironment> env;
    uint64_t policy_sent = 0;  // the generation last sent
    bool open = false;
  };

  void Fly(int k);  // room k's thread
  // The next episode index a room may start now, or -1.
  int64_t Claimable() const;
  bool AllDone() const { return done_ >= total_; }
  void Drop(int k, const std::string& why, int64_t lost_episode);
  void SendPolicyIfNew(int k);
  // Moves done_ over the ended episodes; round ends and the next round's start.
  void Advance();

  RoomPoolOptions options_;
  std::vector<Room> rooms_;
  std::vector<RoomReport> reports_;
  wire::RoomConfig config_;
  std::shared_ptr<const Graph> graph_;
  Broadcast broadcast_{this};

  // Shared by the rooms' threads, under mu_.
  mutable std::mutex mu_;
  std::condition_variable cv_;
  Trainer* trainer_ = nullptr;
  const std::function<void(const EpisodeRecord&, const RoomReport&, uint64_t)>* on_episode_ =
      nullptr;
  const std::function<void(int)>* on_round_end_ = nullptr;
  int64_t total_ = 0;
  int64_t next_ = 0;            // the next index never handed out
  std::set<int64_t> returned_;  // indices of dropped rooms' episodes, to fly again
  std::vector<bool> ended_;     // per index
  int64_t done_ = 0;            // every index before it has ended
  int round_ = 0;               // the round the trainer has entered
  int in_flight_ = 0;
  bool stopping_ = false;
  std::atomic<bool> finished_{false};  // the clients' waits end (all done, stopped or failed)
  uint64_t policy_generation_ = 0;
  std::string policy_format_, policy_bytes_;
  int policy_version_ = 0;
  std::string error_;  // an exception from the trainer or a callback, rethrown by Train
};

}  // namespace skylane::learner
