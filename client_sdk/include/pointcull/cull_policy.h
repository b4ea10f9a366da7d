#ifndef POINTCULL_CULL_POLICY_H_
#define POINTCULL_CULL_POLICY_H_

/// \file
/// The send-or-cull decision on a frame's scene entropy, with a threshold the server may change at
/// any time from another thread.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>

#include "pointcull/export.h"
#include "pointcull/status.h"

namespace pointcull {

enum class CullMode {
  /// Send when |H - H_last_sent| >= threshold. The default: comparing with the last *transmitted*
  /// frame means slow drift accumulates until it crosses the threshold, so a scene that changes a
  /// little every frame is still sent now and then. (Comparing with the previous captured frame,
  /// kDeltaPrevious, never sees a drift whose per-frame step stays below the threshold.)
  kDelta,
  /// Send when |H - H_previous_captured| >= threshold (the authors' reference code).
  kDeltaPrevious,
  /// Send when H >= threshold (the literal reading of the paper's Section III-B).
  kAbsolute,
  /// Send every frame.
  kSendAll,
};

/// "delta", "delta_previous", "absolute", "send_all".
POINTCULL_EXPORT const char* CullModeName(CullMode mode);
POINTCULL_EXPORT Result<CullMode> ParseCullMode(const char* name);

struct CullPolicyOptions {
  CullMode mode = CullMode::kDelta;
  double initial_threshold = 0.02;
  /// Safety net: send anyway after this many consecutive culled frames (0 = off).
  std::uint32_t force_after_frames = 0;
  /// Safety net: send anyway when nothing was sent for this long (0 = off).
  std::chrono::milliseconds force_after = std::chrono::milliseconds(0);
};

enum class CullVerdict {
  kSend,        ///< the entropy test passed (or the first frame)
  kSendForced,  ///< the entropy test failed but the safety net fired
  kSendObjects, ///< the entropy test failed but the object count changed (object_guard.h)
  kCull,
};

/// Thread-safety: Decide() from one thread (the sensor thread); SetThreshold()/threshold() from any
/// thread. A threshold set while a Decide() runs takes effect from the next frame: Decide() reads the
/// threshold once.
class POINTCULL_EXPORT CullPolicy {
 public:
  explicit CullPolicy(const CullPolicyOptions& options = {});

  /// Decides for a frame of entropy `entropy` captured at `now`, and records it. A frame whose
  /// object count differs from the last sent frame's (`objects_changed`) is sent whatever its
  /// entropy; it does not become the delta test's reference (the test's own sends do).
  CullVerdict Decide(double entropy, std::chrono::steady_clock::time_point now, bool objects_changed = false);

  /// Applies a threshold update (negative or non-finite values are refused).
  Status SetThreshold(double threshold);
  double threshold() const { return threshold_.load(std::memory_order_acquire); }
  CullMode mode() const { return options_.mode; }
  std::uint32_t culled_in_a_row() const { return culled_in_a_row_; }

 private:
  CullPolicyOptions options_;
  std::atomic<double> threshold_;
  std::optional<double> last_sent_entropy_;
  std::optional<double> previous_entropy_;
  std::chrono::steady_clock::time_point last_sent_time_{};
  std::uint32_t culled_in_a_row_ = 0;
};

}  // namespace pointcull

#endif  // POINTCULL_CULL_POLICY_H_
