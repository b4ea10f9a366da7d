#include "core/frame_processor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <span>

#include "pointcull_internal/micros.h"
#include "pointcull/payload_header.h"
#include "core/frame_pipeline.h"

namespace pointcull::service {
using detail::MicrosSince;

namespace {
bool IsUnitPlane(const std::array<float, 4>& p) {
  for (const float c : p) {
    if (!std::isfinite(c)) return false;
  }
  const double length = std::sqrt(double{p[0]} * p[0] + double{p[1]} * p[1] + double{p[2]} * p[2]);
  return std::abs(length - 1.0) <= 1e-3;
}
}  // namespace

FrameProcessor::FrameProcessor(FrameProcessorOptions options, const FramePipeline* pipeline)
    : options_(std::move(options)), pipeline_(pipeline) {}

FrameOutcome FrameProcessor::Process(const FrameInput& input, SessionVision* session) const {
  FrameOutcome out;
  out.sequence = input.sequence;
  const auto start = std::chrono::steady_clock::now();
  const std::span<const std::uint8_t> bytes(
      reinterpret_cast<const std::uint8_t*>(input.payload.data()), input.payload.size());

  // The header is checked against the frame message before any codec runs.
  Result<PayloadHeader> header = ParsePayloadHeader(bytes, options_.limits);
  if (!header.ok()) {
    out.error = header.status();
  } else if (header->codec != input.codec) {
    out.error = Status(ErrorCode::kCodecMismatch,
                       std::string("frame says codec ") + CodecName(input.codec) +
                           ", payload header says " + CodecName(header->codec));
  } else if (std::find(options_.codecs.begin(), options_.codecs.end(), input.codec) ==
             options_.codecs.end()) {
    out.error = Status(ErrorCode::kCodecMismatch,
                       std::string("codec ") + CodecName(input.codec) +
                           " is not enabled on this server");
  } else if (input.support_plane && !IsUnitPlane(*input.support_plane)) {
    out.error = Status(ErrorCode::kInvalidArgument,
                       "support_plane must be finite with a unit-length normal (a, b, c)");
  } else if (header->point_count != input.declared_points) {
    out.error = Status(ErrorCode::kPointCountMismatch,
                       "frame declares " + std::to_string(input.declared_points) +
                           " points, payload header " + std::to_string(header->point_count));
  }
  Result<PointCloud> cloud = out.error;
  if (out.error.ok()) {
    // No try here: the wire library's DecodePayload turns its decoders' exceptions into a Status
    // (its boundary), and the stream reactor catches anything else at its entry.
    cloud = sandbox::DecodeUntrustedPayload(bytes, options_.limits, options_.sandbox, input.isolation_key);
    if (!cloud.ok()) out.error = cloud.status();
  }
  if (out.error.ok() && (header->flags & kPayloadFlagInvalidPoints) != 0) {
    // An organized frame's invalid pixels, kept in place on the wire: the pipeline takes points.
    std::erase_if(cloud->points, [](const PointXYZRGB& p) { return !p.IsFinite(); });
    cloud->width = static_cast<std::uint32_t>(cloud->points.size());
    cloud->height = 1;
    if (cloud->points.empty()) out.error = Status(ErrorCode::kEmpty, "organized frame holds only invalid (NaN) pixels");
  }
  out.times.decode_us = MicrosSince(start);
  if (!out.error.ok()) return out;
  out.decoded_points = static_cast<std::uint32_t>(cloud->size());
  if (pipeline_ != nullptr && session != nullptr) {
    try {
      FrameAnalysis analysis = pipeline_->Analyze(*cloud, input.support_plane, *session, out.times);
      out.objects = std::move(analysis.objects);
      out.step = analysis.step;
      out.analysed_depth_m = analysis.analysed_depth_m;
    } catch (const std::exception& e) {
      out.error = Status(ErrorCode::kInternal, std::string("vision pipeline failed: ") + e.what());
    }
  }
  return out;
}

}  // namespace pointcull::service
