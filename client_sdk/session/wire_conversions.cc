#include "wire_conversions.h"

#include <algorithm>

namespace pointcull::detail {

ErrorCode FrameErrorFromWire(v1::FrameErrorCode code) {
  switch (code) {
    case v1::FRAME_ERROR_TRUNCATED: return ErrorCode::kTruncated;
    case v1::FRAME_ERROR_CORRUPT: return ErrorCode::kCorrupt;
    case v1::FRAME_ERROR_UNSUPPORTED_VERSION: return ErrorCode::kUnsupportedVersion;
    case v1::FRAME_ERROR_CODEC_MISMATCH: return ErrorCode::kCodecMismatch;
    case v1::FRAME_ERROR_TOO_MANY_POINTS: return ErrorCode::kTooManyPoints;
    case v1::FRAME_ERROR_POINT_COUNT_MISMATCH: return ErrorCode::kPointCountMismatch;
    case v1::FRAME_ERROR_NON_FINITE_POINT: return ErrorCode::kNonFinitePoint;
    case v1::FRAME_ERROR_EMPTY: return ErrorCode::kEmpty;
    case v1::FRAME_ERROR_SIZE_LIMIT: return ErrorCode::kSizeLimit;
    case v1::FRAME_ERROR_INTERNAL: return ErrorCode::kInternal;
    case v1::FRAME_ERROR_INVALID_ARGUMENT: return ErrorCode::kInvalidArgument;
    case v1::FRAME_ERROR_RATE_LIMITED: return ErrorCode::kRateLimited;
    case v1::FRAME_ERROR_OVERLOADED: return ErrorCode::kOverloaded;
    default: return ErrorCode::kInternal;  // UNSPECIFIED, or newer than this SDK
  }
}

ThresholdChangeReason ThresholdChangeReasonFromWire(v1::ThresholdChangeReason reason) {
  switch (reason) {
    case v1::THRESHOLD_CHANGE_REASON_LABEL_MISMATCH: return ThresholdChangeReason::kLabelMismatch;
    case v1::THRESHOLD_CHANGE_REASON_LABEL_MATCH: return ThresholdChangeReason::kLabelMatch;
    case v1::THRESHOLD_CHANGE_REASON_SESSION_START: return ThresholdChangeReason::kSessionStart;
    default: return ThresholdChangeReason::kUnspecified;
  }
}

SessionLimits FromWire(const v1::ServerLimits& l) {
  return SessionLimits{l.max_message_bytes(), l.max_points_per_frame(), l.max_in_flight_frames(),
                       l.max_frames_per_second()};
}

std::chrono::system_clock::time_point WallTimeOf(std::chrono::steady_clock::time_point steady) {
  using std::chrono::steady_clock;
  using std::chrono::system_clock;
  steady_clock::time_point before{}, after{};
  system_clock::time_point wall{};
  auto width = steady_clock::duration::max();
  for (int attempt = 0; attempt < 8; ++attempt) {
    const auto b = steady_clock::now();
    const auto w = system_clock::now();
    const auto a = steady_clock::now();
    if (a - b < width) width = a - b, before = b, after = a, wall = w;
    if (width <= std::chrono::microseconds(50)) break;
  }
  const auto middle = before + (after - before) / 2;
  return wall - std::chrono::duration_cast<system_clock::duration>(middle - steady);
}

void SetWallTime(std::chrono::system_clock::time_point wall, google::protobuf::Timestamp* out) {
  const std::int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wall.time_since_epoch()).count();
  std::int64_t seconds = ns / 1000000000;
  std::int64_t nanos = ns % 1000000000;
  if (nanos < 0) {  // Timestamp's nanos are never negative
    nanos += 1000000000;
    --seconds;
  }
  out->set_seconds(seconds);
  out->set_nanos(static_cast<std::int32_t>(nanos));
}

std::chrono::system_clock::time_point WallTimeFromWire(const google::protobuf::Timestamp& t) {
  // Clamped to +-285 years around the epoch, so any Timestamp a server sends converts without overflow.
  const std::int64_t seconds = std::clamp<std::int64_t>(t.seconds(), -9'000'000'000, 9'000'000'000);
  const std::int64_t ns = seconds * 1000000000 + std::clamp<std::int64_t>(t.nanos(), 0, 999'999'999);
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(ns)));
}

v1::CullMode ToWire(CullMode m) {
  switch (m) {
    case CullMode::kDelta: return v1::CULL_MODE_DELTA;
    case CullMode::kDeltaPrevious: return v1::CULL_MODE_DELTA_PREVIOUS;
    case CullMode::kAbsolute: return v1::CULL_MODE_ABSOLUTE;
    case CullMode::kSendAll: return v1::CULL_MODE_SEND_ALL;
  }
  return v1::CULL_MODE_UNSPECIFIED;
}

FrameResultInfo FromWire(const v1::FrameResult& r) {
  FrameResultInfo info;
  info.sequence = r.sequence();
  info.threshold = r.entropy_threshold();
  info.server_us = r.timings().total_us();
  info.decoded_points = r.decoded_point_count();
  info.analysed_depth_m = r.analysed_depth_m();
  if (r.has_capture_time()) info.stamp.capture_time = WallTimeFromWire(r.capture_time());
  info.stamp.frame_id = r.frame_id();
  info.model_id = r.model_id();
  if (r.has_error()) {
    const ErrorCode code = FrameErrorFromWire(r.error().code());
    // kInternal for a code this build cannot name: keep the wire's number for whoever reads it.
    const bool known = code != ErrorCode::kInternal || r.error().code() == v1::FRAME_ERROR_INTERNAL;
    info.error = Status(code, known ? r.error().message()
                                    : "frame error code " + std::to_string(r.error().code()) + ": " +
                                          r.error().message());
  }
  for (const auto& o : r.objects()) {
    ObjectLabel l;
    l.track_id = o.track_id();
    l.label = o.label();
    l.confidence = o.confidence();
    l.centroid = {o.centroid().x(), o.centroid().y(), o.centroid().z()};
    l.bbox_min = {o.bounding_box().min().x(), o.bounding_box().min().y(), o.bounding_box().min().z()};
    l.bbox_max = {o.bounding_box().max().x(), o.bounding_box().max().y(), o.bounding_box().max().z()};
    l.point_count = o.point_count();
    info.objects.push_back(std::move(l));
  }
  return info;
}

}  // namespace pointcull::detail
