#ifndef POINTCULL_SERVICE_METRICS_SERVER_METRICS_H_
#define POINTCULL_SERVICE_METRICS_SERVER_METRICS_H_

// The server's Prometheus metrics (names, types and labels are documented in README's metrics
// table). Label values are bounded: codecs, frame error codes, stages, model labels, end reasons —
// never session or robot ids.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "pointcull/codec.h"
#include "core/frame_processor.h"

namespace prometheus {
class Registry;
}

namespace pointcull::service {

/// A frame message as the metrics take it: the robot's own accounting and report.
struct ReceivedFrame {
  Codec codec = Codec::kRaw;
  std::size_t payload_bytes = 0;
  std::uint32_t culled_frames = 0;     ///< culled since the robot's previous sent frame
  std::uint64_t culled_raw_bytes = 0;  ///< their raw bytes
  std::uint64_t raw_bytes = 0;         ///< this frame's raw bytes
  double scene_entropy = 0;            ///< nats; 0 or non-finite: not observed
  bool forced = false;                 ///< sent by the robot's safety net
};

/// The sdk_version label of a SessionStart.sdk_version: "major.minor" of a version that starts
/// with one ("0.1.0" and "0.1.2-rc1" are "0.1"; at most 3 digits each, leading zeros dropped),
/// "unknown" when empty, "other" otherwise. ServerMetrics also makes every value past the first
/// 16 distinct ones "other": the label stays bounded whatever robots send.
std::string SdkVersionLabel(std::string_view sdk_version);

/// Capture-to-result latencies outside [0, kMaxCaptureToResultSeconds] are clock skew between
/// robot and server, not latency: counted, not observed.
inline constexpr double kMaxCaptureToResultSeconds = 3600;

/// Thread-safety: every method may be called from any thread (prometheus-cpp metrics are atomic).
class ServerMetrics {
 public:
  explicit ServerMetrics(std::shared_ptr<prometheus::Registry> registry);
  ~ServerMetrics();

  /// `sdk_version`: the robot's SessionStart.sdk_version (SdkVersionLabel).
  void SessionStarted(bool resumed, std::string_view sdk_version = {});
  /// A stream ended with this gRPC status code name, e.g. "UNAUTHENTICATED": an accepted session
  /// (`accepted`, which also leaves pointcull_sessions_active) or a refused one, so a wave of bad
  /// tokens or a full replica shows.
  void SessionEnded(const std::string& code, bool accepted);
  /// A model reload (SIGHUP or a changed file) took the new file or refused it.
  void ModelReloaded(bool ok);
  /// The replica has been shedding frames for a second (its classifier health is NOT_SERVING).
  void SetSaturated(bool saturated);
  /// A frame message arrived.
  void FrameReceived(const ReceivedFrame& frame);
  void FrameProcessed(const FrameOutcome& outcome, std::uint32_t queue_wait_us, double threshold,
                      const std::vector<std::string>& labels);
  /// A processed frame's result was written, `seconds` after the frame's capture time (the robot's
  /// wall clock against this server's): observed in pointcull_capture_to_result_seconds when in
  /// [0, kMaxCaptureToResultSeconds], else counted in pointcull_capture_time_skewed_total.
  void ResultWritten(double capture_to_result_seconds);
  void InFlight(int delta);
  /// The model new sessions get (pointcull_model_info's one series), at start and on each reload.
  void SetModel(const std::string& model_id, const std::string& version);

  std::shared_ptr<prometheus::Registry> registry() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_METRICS_SERVER_METRICS_H_
