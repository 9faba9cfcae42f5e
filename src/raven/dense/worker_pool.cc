#include "raven/dense/worker_pool.h"

#include <chrono>
#include <stdexcept>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace raven::dense {
namespace {

void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

// Spins until done() or kSpinMicroseconds have passed; returns done().
template <typename Done>
bool SpinFor(Done done) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point until = Clock::now() + std::chrono::microseconds(WorkerPool::kSpinMicroseconds);
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (done()) return true;
      CpuRelax();
    }
    if (Clock::now() >= until) return done();
  }
}

}  // namespace

WorkerPool::WorkerPool(int threads) : size_(threads) {
  if (threads < 1) throw std::invalid_argument("WorkerPool: threads must be >= 1, got " + std::to_string(threads));
  workers_.reserve(threads - 1);
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true, std::memory_order_release);
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::Call(int index) {
  try {
    invoke_(ctx_, index);
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_) error_ = std::current_exception();
  }
}

void WorkerPool::RunErased(Invoker invoke, void* ctx) {
  if (workers_.empty()) {
    invoke(ctx, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    invoke_ = invoke;
    ctx_ = ctx;
    error_ = nullptr;
    pending_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
    // Release: a worker that sees the new generation sees invoke_ and ctx_.
    generation_.fetch_add(1, std::memory_order_release);
  }
  start_cv_.notify_all();
  Call(0);
  const auto all_done = [this] { return pending_.load(std::memory_order_acquire) == 0; };
  std::exception_ptr error;
  {
    const bool done = SpinFor(all_done);
    std::unique_lock<std::mutex> lock(mutex_);
    if (!done) done_cv_.wait(lock, all_done);
    error = error_;
    error_ = nullptr;
  }
  if (error) std::rethrow_exception(error);
}

void WorkerPool::WorkerLoop(int index) {
  long seen = 0;
  for (;;) {
    const auto started = [&] {
      return stop_.load(std::memory_order_acquire) || generation_.load(std::memory_order_acquire) != seen;
    };
    if (!SpinFor(started)) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, started);
    }
    if (stop_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);
    Call(index);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      // Under the mutex, so that the caller cannot test pending_ and then
      // miss this notification before it waits.
      std::lock_guard<std::mutex> lock(mutex_);
      done_cv_.notify_one();
    }
  }
}

}  // namespace raven::dense
