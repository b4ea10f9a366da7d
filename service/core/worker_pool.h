#ifndef POINTCULL_SERVICE_CORE_WORKER_POOL_H_
#define POINTCULL_SERVICE_CORE_WORKER_POOL_H_

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace pointcull::service {

/// A fixed set of threads running submitted tasks in FIFO order. The gRPC reactors hand their CPU
/// work here so that no reaction blocks.
/// Thread-safety: every method may be called from any thread.
class WorkerPool {
 public:
  /// `thread_init` runs first on every worker thread (e.g. to set per-thread library state).
  explicit WorkerPool(int threads, std::function<void()> thread_init = {});
  /// Runs the tasks already queued, then joins the threads.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues `task`. After the destructor has started, tasks are still run (it drains the queue).
  void Submit(std::function<void()> task);
  /// Tasks waiting for a thread (not counting running ones).
  std::size_t queued() const;
  int threads() const { return static_cast<int>(threads_.size()); }

 private:
  void Run();

  mutable std::mutex mu_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_WORKER_POOL_H_
