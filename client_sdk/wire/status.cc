#include "pointcull/status.h"

namespace pointcull {

const char* ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk: return "ok";
    case ErrorCode::kInvalidArgument: return "invalid_argument";
    case ErrorCode::kTruncated: return "truncated";
    case ErrorCode::kCorrupt: return "corrupt";
    case ErrorCode::kUnsupportedVersion: return "unsupported_version";
    case ErrorCode::kCodecMismatch: return "codec_mismatch";
    case ErrorCode::kTooManyPoints: return "too_many_points";
    case ErrorCode::kPointCountMismatch: return "point_count_mismatch";
    case ErrorCode::kNonFinitePoint: return "non_finite_point";
    case ErrorCode::kEmpty: return "empty";
    case ErrorCode::kSizeLimit: return "size_limit";
    case ErrorCode::kIo: return "io";
    case ErrorCode::kInternal: return "internal";
    case ErrorCode::kRateLimited: return "rate_limited";
    case ErrorCode::kSessionFailed: return "session_failed";
    case ErrorCode::kOverloaded: return "overloaded";
  }
  return "unknown";
}

std::string Status::ToString() const {
  if (ok()) return "ok";
  return std::string(ErrorCodeName(code_)) + ": " + message_;
}

}  // namespace pointcull
