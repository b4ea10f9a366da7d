#include "wire_errors.h"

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

}  // namespace pointcull::detail
