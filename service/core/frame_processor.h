#ifndef POINTCULL_SERVICE_CORE_FRAME_PROCESSOR_H_
#define POINTCULL_SERVICE_CORE_FRAME_PROCESSOR_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "decode/decode_sandbox.h"
#include "pointcull/codec.h"
#include "pointcull/status.h"
#include "core/threshold_controller.h"

namespace pointcull::service {

/// The support plane (table, floor) the robot removed from a frame, when it found one:
/// a x + b y + c z + d = 0 with a unit normal, in the frame's coordinates.
using SupportPlane = std::optional<std::array<float, 4>>;

/// One frame as the core sees it: no protobuf, no gRPC.
struct FrameInput {
  std::uint64_t sequence = 0;
  Codec codec = Codec::kRaw;
  /// Header + codec bytes; must stay alive during Process().
  std::string_view payload;
  /// The point count the frame message declared (checked against the payload header).
  std::uint32_t declared_points = 0;
  /// What the robot's filter removed as the dominant plane; lets the pipeline join the pieces of
  /// hollow objects (rim_merge.h). Checked: finite, unit normal.
  SupportPlane support_plane;
  /// Frames with different keys never share a decoder helper process (decode_sandbox.h).
  std::uint64_t isolation_key = 0;
};

/// Microseconds spent per stage.
struct StageTimes {
  std::uint32_t decode_us = 0;
  std::uint32_t segment_us = 0;
  std::uint32_t normals_us = 0;
  std::uint32_t describe_us = 0;
  std::uint32_t classify_us = 0;
  std::uint32_t track_us = 0;
};

struct DetectedObjectOut {
  std::uint32_t track_id = 0;
  std::string label;
  std::int32_t label_id = -1;
  float confidence = 0.0F;
  std::array<float, 3> centroid{};
  std::array<float, 3> bbox_min{};
  std::array<float, 3> bbox_max{};
  std::uint32_t point_count = 0;
};

struct FrameOutcome {
  std::uint64_t sequence = 0;
  /// Non-OK: the frame was rejected (a per-frame error, the session goes on).
  Status error;
  std::uint32_t decoded_points = 0;
  /// FrameResult.analysed_depth_m: 0, or the depth (z) the frame was analysed to.
  float analysed_depth_m = 0;
  StageTimes times;
  std::vector<DetectedObjectOut> objects;
  /// Algorithm 2's step for this frame (before == after when nothing changed).
  ThresholdStep step;
};

struct SessionVision;
class FramePipeline;

struct FrameProcessorOptions {
  DecodeLimits limits;
  /// Draco and PCL octree frames decode in helper processes with these limits.
  sandbox::SandboxLimits sandbox;
  /// Codecs this server accepts; others get a codec_mismatch frame error.
  std::vector<Codec> codecs = {Codec::kRaw, Codec::kDraco, Codec::kVoxel};
};

/// Decodes a frame and runs the vision pipeline on it.
/// Thread-safety: Process() is const and may run concurrently for frames of different sessions.
class FrameProcessor {
 public:
  /// `pipeline` may be null (decode only); it must outlive the processor.
  FrameProcessor(FrameProcessorOptions options, const FramePipeline* pipeline);

  /// Decodes `input` and, when a pipeline and `session` are given, analyses it with the session's
  /// tracker and threshold.
  FrameOutcome Process(const FrameInput& input, SessionVision* session) const;
  const FrameProcessorOptions& options() const { return options_; }

 private:
  FrameProcessorOptions options_;
  const FramePipeline* pipeline_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_FRAME_PROCESSOR_H_
