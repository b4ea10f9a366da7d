#ifndef POINTCULL_INTERNAL_FLOW_WINDOW_H_
#define POINTCULL_INTERNAL_FLOW_WINDOW_H_

// Not public API: the session's in-flight window, shared with pointcull-load so the load a bench
// offers reacts to the server as robots do.
//
// TCP's congestion avoidance on frames (additive increase, multiplicative decrease): each answer
// that shows no congestion widens the window by 1/window (one frame per round trip), and a sign of
// congestion halves it, at most once per round trip (frames sent before the halving answer late
// for the same reason). Congestion is a FRAME_ERROR_OVERLOADED, or a round trip over twice the
// least one seen lately plus 50 ms: frames queueing somewhere between the robot and the worker.
// A robot then keeps in flight what the link and the replica take, not more: the rest would only
// wait and come back stale.

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>

namespace pointcull::detail {

/// Thread-safety: none (the session calls it under its lock).
class FlowWindow {
 public:
  using Duration = std::chrono::steady_clock::duration;

  explicit FlowWindow(std::size_t max_frames) : max_(static_cast<double>(std::max<std::size_t>(1, max_frames))), window_(max_) {}

  /// The most the window may open to (the caller's limit, then the server's).
  void SetMax(std::size_t max_frames) {
    max_ = static_cast<double>(std::max<std::size_t>(1, max_frames));
    window_ = std::min(window_, max_);
  }
  /// Frames that may be unanswered now: at least 1.
  std::size_t size() const { return static_cast<std::size_t>(std::max(1.0, window_)); }

  /// The answer to frame `sequence` came `rtt` after it was sent; `overloaded`: the server shed
  /// it. `last_sent` is the newest sequence sent so far (the end of the current round trip).
  void OnAnswer(std::uint64_t sequence, Duration rtt, bool overloaded, std::uint64_t last_sent) {
    // The least round trip of the previous 64 answers: a base that follows a route or a scene
    // that changed, instead of the least ever seen.
    epoch_min_ = std::min(epoch_min_, rtt);
    if (++epoch_answers_ >= kEpochAnswers || base_ == Duration::max()) {
      base_ = epoch_min_;
      if (epoch_answers_ >= kEpochAnswers) {
        epoch_min_ = Duration::max();
        epoch_answers_ = 0;
      }
    }
    const bool late = rtt > 2 * base_ + std::chrono::milliseconds(50);
    if (overloaded || late) {
      if (sequence > recovery_until_) {
        window_ = std::max(1.0, window_ / 2);
        recovery_until_ = last_sent;
        ++decreases_;
      }
      return;
    }
    window_ = std::min(max_, window_ + 1.0 / window_);
  }

  /// Halvings so far (what a bench reports).
  std::uint64_t decreases() const { return decreases_; }

 private:
  static constexpr int kEpochAnswers = 64;
  double max_;
  double window_;
  Duration base_ = Duration::max();
  Duration epoch_min_ = Duration::max();
  int epoch_answers_ = 0;
  std::uint64_t recovery_until_ = 0;
  std::uint64_t decreases_ = 0;
};

}  // namespace pointcull::detail

#endif  // POINTCULL_INTERNAL_FLOW_WINDOW_H_
