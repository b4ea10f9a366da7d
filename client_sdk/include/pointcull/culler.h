#ifndef POINTCULL_CULLER_H_
#define POINTCULL_CULLER_H_

/// \file
/// The robot side of the paper's Section III in one call per frame: filter, voxelize, scene
/// entropy, send-or-cull decision, and encoding of the frames that go out, with savings accounting.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "pointcull/export.h"
#include "pointcull/codec.h"
#include "pointcull/cull_policy.h"
#include "pointcull/frame_filter.h"
#include "pointcull/object_guard.h"
#include "pointcull/point_cloud.h"
#include "pointcull/scene_entropy.h"
#include "pointcull/status.h"

namespace pointcull {

struct CullerOptions {
  FilterOptions filter;
  CullPolicyOptions policy;
  /// Sends frames whose object count changed, whatever their entropy (not in kSendAll mode).
  ObjectGuardOptions object_guard;
  EncodeOptions encode;
  LogBase log_base = LogBase::kNats;
  /// OpenMP reduction for the entropy sum.
  bool parallel_entropy = false;
};

/// A step's three outcomes.
enum class CullOutcome {
  kEncoded,  ///< send `payload`
  kCulled,   ///< nothing to send (entropy test, or nothing survived the filter)
  kError,    ///< `error` says why; the culler stays usable
};

struct CullResult {
  CullOutcome outcome = CullOutcome::kCulled;
  Status error;
  double entropy = 0.0;
  /// The threshold the decision used.
  double threshold = 0.0;
  bool forced = false;  ///< sent by the safety net
  bool objects_changed = false;  ///< sent by the object guard alone
  /// Objects the guard counted in this frame (0 when the guard is off).
  std::uint32_t objects = 0;
  bool empty = false;   ///< nothing survived the filter (culled without consulting the policy)
  std::vector<std::uint8_t> payload;
  std::uint32_t point_count = 0;  ///< points in payload
  std::uint64_t raw_bytes = 0;    ///< this frame's raw size
  /// For the Frame message of an encoded frame: what was culled since the previous sent frame.
  std::uint32_t culled_frames_since_last = 0;
  std::uint64_t culled_raw_bytes_since_last = 0;
  FilterStats filter;
  std::uint32_t filter_us = 0;
  std::uint32_t entropy_us = 0;
  std::uint32_t encode_us = 0;
};

/// Running totals. Values are read individually, so a snapshot taken while Process() runs can be
/// one frame apart between fields.
struct CullerCounters {
  std::uint64_t captured = 0;
  std::uint64_t culled = 0;
  std::uint64_t sent = 0;
  std::uint64_t forced = 0;
  std::uint64_t sent_for_objects = 0;  ///< sent by the object guard alone
  std::uint64_t errors = 0;
  std::uint64_t raw_bytes = 0;       ///< raw size of every captured frame
  std::uint64_t raw_bytes_sent = 0;  ///< raw size of the frames that were sent
  std::uint64_t wire_bytes = 0;      ///< payload bytes produced
};

/// Thread-safety: Process() from one thread at a time (the sensor thread). SetThreshold(),
/// threshold() and counters() from any thread; a threshold update lands between frames.
class POINTCULL_EXPORT Culler {
 public:
  /// kInvalidArgument when an option is out of range.
  static Result<std::unique_ptr<Culler>> Create(const CullerOptions& options);

  CullResult Process(const PointCloud& frame, std::chrono::steady_clock::time_point capture_time);

  Status SetThreshold(double threshold) { return policy_.SetThreshold(threshold); }
  double threshold() const { return policy_.threshold(); }
  CullerCounters counters() const;
  const CullerOptions& options() const { return options_; }

 private:
  explicit Culler(const CullerOptions& options);

  CullerOptions options_;
  FrameFilter filter_;
  CullPolicy policy_;
  FilteredFrame filtered_;
  ObjectCounter object_counter_;
  std::optional<std::uint32_t> objects_last_sent_;
  std::uint32_t culled_since_last_ = 0;
  std::uint64_t culled_raw_since_last_ = 0;
  std::atomic<std::uint64_t> captured_{0}, culled_{0}, sent_{0}, forced_{0}, sent_for_objects_{0}, errors_{0};
  std::atomic<std::uint64_t> raw_bytes_{0}, raw_bytes_sent_{0}, wire_bytes_{0};
};

}  // namespace pointcull

#endif  // POINTCULL_CULLER_H_
