// The stepping machinery of a batch of worlds, shared by VectorEnv and DrpVectorEnv: every world
// stepped at once (on the caller alone when the batch is small, else in slices on a thread pool),
// or any subset queued on the pool and collected in batches as the worlds finish.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "common/env/thread_pool.h"

namespace skylane {

struct WorldBatchConfig {
  // Threads that step worlds: StepAll runs on the caller plus num_threads - 1 workers; Send
  // queues on num_threads workers (at least one).
  int num_threads = 1;
  int spin_us = 200;  // how long an idle worker (and Recv) spins before it sleeps
  // StepAll runs a batch the caller timed under this on the caller alone (a hand-off to a worker
  // costs microseconds: small batches are faster on one thread, so more threads never make a
  // step slower); 0 = always on every thread. Results do not depend on it.
  double parallel_min_us = 50.0;
  ThreadPool::ThreadStarter start_thread;  // empty = std::thread (tests inject a failing one)
};

class WorldBatch {
 public:
  // `name` prefixes the errors ("VectorEnv"). Call Resize before anything else.
  WorldBatch(const WorldBatchConfig& config, std::string name);
  ~WorldBatch();  // waits for the queued steps
  WorldBatch(const WorldBatch&) = delete;
  WorldBatch& operator=(const WorldBatch&) = delete;

  // num_envs worlds; Recv returns batch_size of them (<= 0: all).
  void Resize(int num_envs, int batch_size);
  int num_threads() const { return pool_.size(); }
  int batch_size() const { return batch_size_; }
  bool busy(int env) const { return busy_[env] != 0; }  // sent and not received
  int queued() const;                                   // sent and not finished
  int outstanding() const;                              // sent and not received
  void WaitIdle();  // until no step is queued; finished worlds not received are no longer busy

  // fn(i) for every i in [0, n) on the pool's threads (ThreadPool::ParallelFor).
  void ParallelFor(int n, const std::function<void(int)>& fn) { pool_.ParallelFor(n, fn); }
  // step(env) for every world after WaitIdle: serially on the caller when the caller timed the
  // batch under parallel_min_us (timed again every 256 calls), else in slices on the threads.
  // Every world steps; the first exception is rethrown.
  void StepAll(const std::function<void(int)>& step);
  // Validates env_ids (in range, not busy, not repeated: std::invalid_argument naming the world)
  // and marks them busy, runs load(r, env_ids[r]) on the caller, then queues step(env) for them,
  // one job per worker slice; returns at once.
  void Send(const int32_t* env_ids, int count, const std::function<void(int, int)>& load,
            std::function<void(int)> step);
  // Waits until batch_size sent worlds have finished (all of them when fewer are outstanding)
  // and returns their ids in the order they finished. Throws std::logic_error when none is.
  std::vector<int32_t> Recv();

 private:
  std::string name_;
  int batch_size_ = 0;
  int spin_us_ = 0;
  double parallel_min_us_ = 0.0;
  double serial_batch_us_ = -1.0;  // StepAll's last batch time on the caller alone (-1: unmeasured)
  int64_t steps_ = 0;
  std::vector<uint8_t> busy_;  // per world (guarded by mutex_ while steps are queued)
  mutable std::mutex mutex_;
  std::condition_variable done_cv_;
  std::deque<int32_t> finished_;
  int in_flight_ = 0;
  int recv_want_ = 1;                   // completions Recv is waiting for (guarded by mutex_)
  std::atomic<int> finished_count_{0};  // finished_.size(), read while Recv spins
  ThreadPool pool_;                     // last: its workers stop before the rest is destroyed
};

}  // namespace skylane
