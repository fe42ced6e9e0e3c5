#include "common/env/thread_pool.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <memory>
#include <string>
#include <system_error>

namespace skylane {

ThreadPool::ThreadPool(int threads, int spin_us, const ThreadStarter& start) : spin_us_(spin_us) {
  workers_.reserve(static_cast<size_t>(std::max(0, threads)));
  for (int i = 0; i < threads; ++i) {
    try {
      std::function<void()> body = [this] { WorkerLoop(); };
      workers_.push_back(start ? start(std::move(body)) : std::thread(std::move(body)));
    } catch (const std::system_error& e) {
      // The members are destroyed after this throw: the workers must be gone by then (a
      // condition variable destroyed under a waiting thread hangs, a joinable std::thread
      // terminates the process).
      StopAndJoin();
      throw std::system_error(e.code(), "ThreadPool: cannot start worker thread " +
                                            std::to_string(i + 1) + " of " +
                                            std::to_string(threads));
    } catch (...) {
      StopAndJoin();
      throw;
    }
  }
}

ThreadPool::~ThreadPool() { StopAndJoin(); }

void ThreadPool::StopAndJoin() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
}

bool ThreadPool::TakeJob(std::function<void()>* job) {
  if (jobs_.empty()) return false;
  *job = std::move(jobs_.front());
  jobs_.pop_front();
  pending_.fetch_sub(1, std::memory_order_relaxed);
  return true;
}

void ThreadPool::WorkerLoop() {
  using Clock = std::chrono::steady_clock;
  std::function<void()> job;
  while (true) {
    // Spin a little while nothing is queued, then sleep on the condition variable.
    const auto until = Clock::now() + std::chrono::microseconds(spin_us_);
    while (pending_.load(std::memory_order_relaxed) == 0 && Clock::now() < until) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
      if (stop_ && jobs_.empty()) return;
      TakeJob(&job);
    }
    job();
    job = nullptr;
  }
}

void ThreadPool::Submit(std::function<void()> fn) {
  if (workers_.empty()) {
    fn();
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(fn));
    pending_.fetch_add(1, std::memory_order_relaxed);
  }
  wake_.notify_one();
}

void ThreadPool::SubmitMany(std::vector<std::function<void()>> fns) {
  if (workers_.empty()) {
    for (auto& fn : fns) fn();
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& fn : fns) jobs_.push_back(std::move(fn));
    pending_.fetch_add(static_cast<int64_t>(fns.size()), std::memory_order_relaxed);
  }
  if (fns.size() > 1) {
    wake_.notify_all();
  } else {
    wake_.notify_one();
  }
}

void ThreadPool::ParallelFor(int n, const std::function<void(int)>& fn) {
  if (n <= 0) return;
  // The indices are cut into size() contiguous slices (one per thread, fewer when n is smaller):
  // a thread claims a whole slice with one atomic increment and runs it, so neighbouring indices
  // stay on one thread and no cache line bounces per index. The caller runs slices too (the
  // first, and any a helper has not claimed yet), so a late helper delays nothing.
  // Shared with the helper jobs, which may start after this call returned (when the caller did
  // all the work first, a late helper finds nothing left and only touches this state).
  struct Loop {
    std::function<void(int)> fn;
    int n = 0;
    int slices = 1;
    std::atomic<int> next{0};
    std::atomic<int> active{0};  // helpers inside drain()
    std::mutex error_mutex;
    std::exception_ptr error;
    void Drain() {
      for (int s = next.fetch_add(1); s < slices; s = next.fetch_add(1)) {
        const int begin = static_cast<int>(static_cast<int64_t>(n) * s / slices);
        const int end = static_cast<int>(static_cast<int64_t>(n) * (s + 1) / slices);
        for (int i = begin; i < end; ++i) {
          try {
            fn(i);
          } catch (...) {
            std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
          }
        }
      }
    }
  };
  auto loop = std::make_shared<Loop>();
  loop->fn = fn;
  loop->n = n;
  loop->slices = std::max(1, std::min(size(), n));
  const int helpers = loop->slices - 1;
  for (int h = 0; h < helpers; ++h) {
    Submit([loop] {
      loop->active.fetch_add(1);
      loop->Drain();
      loop->active.fetch_sub(1);
    });
  }
  loop->Drain();
  // Every slice is claimed; wait only for helpers still running one (a helper counts itself
  // active before it claims, so none can be missed).
  while (loop->active.load() > 0) std::this_thread::yield();
  if (loop->error) std::rethrow_exception(loop->error);
}

}  // namespace skylane
