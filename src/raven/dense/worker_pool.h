// A fixed set of worker threads that run one task on every thread at once
// and return when all have finished: the dense matcher splits each pass of
// semi-global matching into image strips, one per thread. Threads are made
// once (in the constructor), so a warm matcher starts no thread per frame.
// A matcher runs a dozen or more passes per frame with short serial steps in
// between; waking a sleeping thread for each (a futex and, on a virtual
// machine, an interrupt to an idle core) costs tens of microseconds, so a
// thread that waits spins for a short while (kSpinMicroseconds) before it
// sleeps.
#pragma once

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace raven::dense {

class WorkerPool {
 public:
  // threads >= 1; threads - 1 workers are started, the caller is thread 0.
  // Throws std::invalid_argument when threads < 1.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int size() const { return size_; }

  // How long a waiting thread spins before it blocks.
  static constexpr int kSpinMicroseconds = 200;

  // Calls fn(index) once for every index in [0, size()) concurrently (index
  // 0 on the calling thread) and returns when all calls have returned. The
  // first exception thrown by any call is rethrown here. Not reentrant.
  template <typename Fn>
  void Run(Fn&& fn) {
    using F = std::remove_reference_t<Fn>;
    RunErased([](void* ctx, int index) { (*static_cast<F*>(ctx))(index); }, &fn);
  }

 private:
  using Invoker = void (*)(void*, int);
  void RunErased(Invoker invoke, void* ctx);
  void WorkerLoop(int index);
  void Call(int index);

  int size_ = 1;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  Invoker invoke_ = nullptr;  // written under mutex_ before generation_ moves
  void* ctx_ = nullptr;
  // Bumped for every Run (under mutex_, read without it by spinning workers).
  std::atomic<long> generation_{0};
  std::atomic<int> pending_{0};  // workers that have not finished the current Run
  std::atomic<bool> stop_{false};
  std::exception_ptr error_;  // guarded by mutex_
};

}  // namespace raven::dense
