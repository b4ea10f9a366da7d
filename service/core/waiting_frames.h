#ifndef POINTCULL_SERVICE_CORE_WAITING_FRAMES_H_
#define POINTCULL_SERVICE_CORE_WAITING_FRAMES_H_

// Overload without collapse: the frames of all sessions that wait for a worker, bounded, and the
// time each may wait. Past the replica's capacity a queue only turns fresh frames into stale
// labels a second late; a robot is better served by a fast "not now" (FRAME_ERROR_OVERLOADED), on
// which its SDK sends less. So a frame is shed, unprocessed, when it arrives with `max_waiting`
// frames already waiting, or when a worker takes it after more than `budget` of waiting.

#include <atomic>
#include <chrono>
#include <cstdint>

namespace pointcull::service {

/// Thread-safety: lock-free; every method from any thread.
class WaitingFrames {
 public:
  WaitingFrames(std::uint32_t max_waiting, std::chrono::steady_clock::duration budget)
      : max_waiting_(max_waiting), budget_(budget) {}

  /// A frame arrives: counted and true when there is room, false (not counted) when max_waiting
  /// frames are waiting already.
  bool TryEnter() {
    std::uint32_t now = waiting_.load(std::memory_order_relaxed);
    do {
      if (now >= max_waiting_) return false;
    } while (!waiting_.compare_exchange_weak(now, now + 1, std::memory_order_relaxed));
    return true;
  }
  /// A counted frame stops waiting: a worker took it, or its stream ended first.
  void Leave() { waiting_.fetch_sub(1, std::memory_order_relaxed); }
  /// Whether a frame that waited `waited` for its worker is too late to be worth processing.
  bool OverBudget(std::chrono::steady_clock::duration waited) const { return waited > budget_; }

  /// Every frame shed (either reason), for the replica's saturation signal.
  void CountShed() { shed_.fetch_add(1, std::memory_order_relaxed); }
  std::uint64_t shed() const { return shed_.load(std::memory_order_relaxed); }
  std::uint32_t waiting() const { return waiting_.load(std::memory_order_relaxed); }
  std::uint32_t max_waiting() const { return max_waiting_; }
  std::chrono::steady_clock::duration budget() const { return budget_; }

 private:
  const std::uint32_t max_waiting_;
  const std::chrono::steady_clock::duration budget_;
  std::atomic<std::uint32_t> waiting_{0};
  std::atomic<std::uint64_t> shed_{0};
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_WAITING_FRAMES_H_
