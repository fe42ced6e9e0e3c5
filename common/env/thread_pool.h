// A small fixed pool of worker threads for stepping worlds: parallel loops and queued jobs.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace skylane {

class ThreadPool {
 public:
  // Starts one worker thread running `body` (std::thread by default; a test passes one that
  // fails, as thread creation does when the address space or the process limit runs out).
  using ThreadStarter = std::function<std::thread(std::function<void()> body)>;

  // `threads` workers (0 = none: everything runs on the caller). An idle worker spins for
  // `spin_us` microseconds before it sleeps, so back-to-back calls do not pay a wake-up. When a
  // worker cannot be started, the ones already running are stopped and joined, and the
  // constructor throws std::system_error saying how many started.
  explicit ThreadPool(int threads, int spin_us = 200, const ThreadStarter& start = {});
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()); }

  // Runs fn(i) for every i in [0, n) on the caller and size() - 1 workers (size() threads in
  // all, the caller alone when size() <= 1), in size() contiguous slices of the indices, each run
  // by one thread in order; returns when all are done. The first exception thrown by fn is
  // rethrown here (the others still run).
  void ParallelFor(int n, const std::function<void(int)>& fn);

  // Queues fn to run on a worker (on the caller, at once, when the pool has no workers).
  void Submit(std::function<void()> fn);
  // Queues several jobs under one lock and one wake-up.
  void SubmitMany(std::vector<std::function<void()>> fns);

 private:
  void WorkerLoop();
  void StopAndJoin();
  bool TakeJob(std::function<void()>* job);

  std::vector<std::thread> workers_;
  int spin_us_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  std::atomic<int64_t> pending_{0};  // queued jobs, read without the lock while spinning
  bool stop_ = false;
};

}  // namespace skylane
