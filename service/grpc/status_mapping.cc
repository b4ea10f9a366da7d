#include "grpc/status_mapping.h"

#include <string>

namespace pointcull::service {

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), std::string(status.message()));
}

v1::FrameErrorCode ToFrameErrorCode(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk: return v1::FRAME_ERROR_UNSPECIFIED;
    case ErrorCode::kTruncated: return v1::FRAME_ERROR_TRUNCATED;
    case ErrorCode::kCorrupt: return v1::FRAME_ERROR_CORRUPT;
    case ErrorCode::kUnsupportedVersion: return v1::FRAME_ERROR_UNSUPPORTED_VERSION;
    case ErrorCode::kCodecMismatch: return v1::FRAME_ERROR_CODEC_MISMATCH;
    case ErrorCode::kTooManyPoints: return v1::FRAME_ERROR_TOO_MANY_POINTS;
    case ErrorCode::kPointCountMismatch: return v1::FRAME_ERROR_POINT_COUNT_MISMATCH;
    case ErrorCode::kNonFinitePoint: return v1::FRAME_ERROR_NON_FINITE_POINT;
    case ErrorCode::kEmpty: return v1::FRAME_ERROR_EMPTY;
    case ErrorCode::kSizeLimit: return v1::FRAME_ERROR_SIZE_LIMIT;
    case ErrorCode::kInvalidArgument: return v1::FRAME_ERROR_INVALID_ARGUMENT;
    case ErrorCode::kIo:
    case ErrorCode::kInternal:
    case ErrorCode::kSessionFailed:  // the robot's side of a session; no frame ends with it
      return v1::FRAME_ERROR_INTERNAL;
    case ErrorCode::kRateLimited: return v1::FRAME_ERROR_RATE_LIMITED;
    case ErrorCode::kOverloaded: return v1::FRAME_ERROR_OVERLOADED;
  }
  return v1::FRAME_ERROR_INTERNAL;
}

}  // namespace pointcull::service
