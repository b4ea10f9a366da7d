#ifndef POINTCULL_SERVICE_METRICS_SERVER_METRICS_H_
#define POINTCULL_SERVICE_METRICS_SERVER_METRICS_H_

// The server's Prometheus metrics (names, types and labels are documented in README's metrics
// table). Label values are bounded: codecs, frame error codes, stages, model labels, end reasons —
// never session or robot ids.

#include <cstdint>
#include <memory>
#include <string>

#include "pointcull/codec.h"
#include "core/frame_processor.h"

namespace prometheus {
class Registry;
}

namespace pointcull::service {

/// Thread-safety: every method may be called from any thread (prometheus-cpp metrics are atomic).
class ServerMetrics {
 public:
  explicit ServerMetrics(std::shared_ptr<prometheus::Registry> registry);
  ~ServerMetrics();

  void SessionStarted(bool resumed);
  void SessionEnded(const std::string& reason);
  /// A frame message arrived; the culling fields are the robot's own accounting.
  void FrameReceived(Codec codec, std::size_t payload_bytes, std::uint32_t culled_frames,
                     std::uint64_t culled_raw_bytes, std::uint64_t raw_bytes);
  void FrameProcessed(const FrameOutcome& outcome, std::uint32_t queue_wait_us, double threshold,
                      const std::vector<std::string>& labels);
  void InFlight(int delta);
  void SetModel(const std::string& model_id, const std::string& version);

  std::shared_ptr<prometheus::Registry> registry() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_METRICS_SERVER_METRICS_H_
