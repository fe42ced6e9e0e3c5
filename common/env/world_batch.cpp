#include "common/env/world_batch.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <stdexcept>

namespace skylane {

WorldBatch::WorldBatch(const WorldBatchConfig& config, std::string name)
    : name_(std::move(name)),
      spin_us_(config.spin_us),
      parallel_min_us_(config.parallel_min_us),
      pool_(std::max(1, config.num_threads), config.spin_us, config.start_thread) {}

WorldBatch::~WorldBatch() { WaitIdle(); }

void WorldBatch::Resize(int num_envs, int batch_size) {
  WaitIdle();
  busy_.assign(static_cast<size_t>(num_envs), 0);
  batch_size_ = batch_size <= 0 ? num_envs : std::min(batch_size, num_envs);
}

int WorldBatch::queued() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return in_flight_;
}

int WorldBatch::outstanding() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return in_flight_ + static_cast<int>(finished_.size());
}

void WorldBatch::WaitIdle() {
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [this] { return in_flight_ == 0; });
  for (int32_t env : finished_) busy_[env] = 0;
  finished_.clear();
  finished_count_.store(0, std::memory_order_release);
}

void WorldBatch::StepAll(const std::function<void(int)>& step) {
  WaitIdle();
  const int n = static_cast<int>(busy_.size());
  const bool measure =
      pool_.size() > 1 && parallel_min_us_ > 0.0 && (serial_batch_us_ < 0.0 || steps_ % 256 == 0);
  ++steps_;
  if (pool_.size() <= 1 || measure ||
      (serial_batch_us_ >= 0.0 && serial_batch_us_ < parallel_min_us_)) {
    const auto t0 = std::chrono::steady_clock::now();
    std::exception_ptr error;  // as ParallelFor: every world steps, the first error is rethrown
    for (int i = 0; i < n; ++i) {
      try {
        step(i);
      } catch (...) {
        if (!error) error = std::current_exception();
      }
    }
    if (error) std::rethrow_exception(error);
    if (pool_.size() > 1 && (measure || steps_ % 64 == 0)) {
      serial_batch_us_ =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    }
    return;
  }
  pool_.ParallelFor(n, step);
}

void WorldBatch::Send(const int32_t* env_ids, int count, const std::function<void(int, int)>& load,
                      std::function<void(int)> step) {
  const int n = static_cast<int>(busy_.size());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (int r = 0; r < count; ++r) {
      const int32_t env = env_ids[r];
      if (env < 0 || env >= n) {
        throw std::invalid_argument(name_ + ".send: env id " + std::to_string(env) +
                                    " outside 0.." + std::to_string(n - 1));
      }
      if (busy_[env]) {
        throw std::invalid_argument(name_ + ".send: world " + std::to_string(env) +
                                    " was sent and not received yet");
      }
      for (int q = 0; q < r; ++q) {
        if (env_ids[q] == env) {
          throw std::invalid_argument(name_ + ".send: world " + std::to_string(env) +
                                      " twice in one call");
        }
      }
    }
    for (int r = 0; r < count; ++r) busy_[env_ids[r]] = 1;
    in_flight_ += count;
  }
  for (int r = 0; r < count; ++r) load(r, env_ids[r]);
  // One job per worker, each a contiguous slice of the worlds sent: a world is not handed from
  // thread to thread, and the finished ones of a slice are reported under one lock.
  const int slices = std::max(1, std::min(pool_.size(), count));
  std::vector<std::function<void()>> jobs;
  jobs.reserve(slices);
  auto shared_step = std::make_shared<std::function<void(int)>>(std::move(step));
  for (int k = 0; k < slices; ++k) {
    std::vector<int> slice(env_ids + static_cast<int64_t>(count) * k / slices,
                           env_ids + static_cast<int64_t>(count) * (k + 1) / slices);
    jobs.push_back([this, shared_step, slice = std::move(slice)] {
      for (int env : slice) (*shared_step)(env);
      bool wake = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        finished_.insert(finished_.end(), slice.begin(), slice.end());
        finished_count_.store(static_cast<int>(finished_.size()), std::memory_order_release);
        in_flight_ -= static_cast<int>(slice.size());
        // Wake the receiver only when its batch is complete (or nothing is left in flight).
        wake = static_cast<int>(finished_.size()) >= recv_want_ || in_flight_ == 0;
      }
      if (wake) done_cv_.notify_all();
    });
  }
  pool_.SubmitMany(std::move(jobs));
}

std::vector<int32_t> WorldBatch::Recv() {
  std::unique_lock<std::mutex> lock(mutex_);
  const int outstanding = in_flight_ + static_cast<int>(finished_.size());
  if (outstanding == 0) throw std::logic_error(name_ + ".recv: no world was sent");
  const int want = std::min(batch_size_, outstanding);
  if (static_cast<int>(finished_.size()) < want && spin_us_ > 0) {
    // Spin a little before sleeping: a batch is often back within microseconds.
    lock.unlock();
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(spin_us_);
    while (finished_count_.load(std::memory_order_acquire) < want &&
           std::chrono::steady_clock::now() < until) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
    lock.lock();
  }
  recv_want_ = want;
  done_cv_.wait(lock, [&] { return static_cast<int>(finished_.size()) >= want; });
  recv_want_ = 1;
  std::vector<int32_t> ids(finished_.begin(), finished_.begin() + want);
  finished_.erase(finished_.begin(), finished_.begin() + want);
  finished_count_.store(static_cast<int>(finished_.size()), std::memory_order_release);
  for (int32_t env : ids) busy_[env] = 0;
  return ids;
}

}  // namespace skylane
