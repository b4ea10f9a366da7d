// The session's error surface: names of its codes and which of them end a session for good.
#include <grpcpp/support/status_code_enum.h>

#include <string>

#include "pointcull/session.h"

namespace pointcull {

// StreamCode promises grpc::StatusCode's values, so a status converts by a cast.
static_assert(static_cast<int>(StreamCode::kOk) == grpc::StatusCode::OK);
static_assert(static_cast<int>(StreamCode::kCancelled) == grpc::StatusCode::CANCELLED);
static_assert(static_cast<int>(StreamCode::kUnknown) == grpc::StatusCode::UNKNOWN);
static_assert(static_cast<int>(StreamCode::kInvalidArgument) == grpc::StatusCode::INVALID_ARGUMENT);
static_assert(static_cast<int>(StreamCode::kDeadlineExceeded) == grpc::StatusCode::DEADLINE_EXCEEDED);
static_assert(static_cast<int>(StreamCode::kNotFound) == grpc::StatusCode::NOT_FOUND);
static_assert(static_cast<int>(StreamCode::kAlreadyExists) == grpc::StatusCode::ALREADY_EXISTS);
static_assert(static_cast<int>(StreamCode::kPermissionDenied) == grpc::StatusCode::PERMISSION_DENIED);
static_assert(static_cast<int>(StreamCode::kResourceExhausted) == grpc::StatusCode::RESOURCE_EXHAUSTED);
static_assert(static_cast<int>(StreamCode::kFailedPrecondition) == grpc::StatusCode::FAILED_PRECONDITION);
static_assert(static_cast<int>(StreamCode::kAborted) == grpc::StatusCode::ABORTED);
static_assert(static_cast<int>(StreamCode::kOutOfRange) == grpc::StatusCode::OUT_OF_RANGE);
static_assert(static_cast<int>(StreamCode::kUnimplemented) == grpc::StatusCode::UNIMPLEMENTED);
static_assert(static_cast<int>(StreamCode::kInternal) == grpc::StatusCode::INTERNAL);
static_assert(static_cast<int>(StreamCode::kUnavailable) == grpc::StatusCode::UNAVAILABLE);
static_assert(static_cast<int>(StreamCode::kDataLoss) == grpc::StatusCode::DATA_LOSS);
static_assert(static_cast<int>(StreamCode::kUnauthenticated) == grpc::StatusCode::UNAUTHENTICATED);

const char* ThresholdChangeReasonName(ThresholdChangeReason reason) {
  switch (reason) {
    case ThresholdChangeReason::kUnspecified: return "unspecified";
    case ThresholdChangeReason::kLabelMismatch: return "label_mismatch";
    case ThresholdChangeReason::kLabelMatch: return "label_match";
    case ThresholdChangeReason::kSessionStart: return "session_start";
  }
  return "unspecified";
}

const char* StreamCodeName(StreamCode code) {
  switch (code) {
    case StreamCode::kOk: return "OK";
    case StreamCode::kCancelled: return "CANCELLED";
    case StreamCode::kUnknown: return "UNKNOWN";
    case StreamCode::kInvalidArgument: return "INVALID_ARGUMENT";
    case StreamCode::kDeadlineExceeded: return "DEADLINE_EXCEEDED";
    case StreamCode::kNotFound: return "NOT_FOUND";
    case StreamCode::kAlreadyExists: return "ALREADY_EXISTS";
    case StreamCode::kPermissionDenied: return "PERMISSION_DENIED";
    case StreamCode::kResourceExhausted: return "RESOURCE_EXHAUSTED";
    case StreamCode::kFailedPrecondition: return "FAILED_PRECONDITION";
    case StreamCode::kAborted: return "ABORTED";
    case StreamCode::kOutOfRange: return "OUT_OF_RANGE";
    case StreamCode::kUnimplemented: return "UNIMPLEMENTED";
    case StreamCode::kInternal: return "INTERNAL";
    case StreamCode::kUnavailable: return "UNAVAILABLE";
    case StreamCode::kDataLoss: return "DATA_LOSS";
    case StreamCode::kUnauthenticated: return "UNAUTHENTICATED";
  }
  return "UNKNOWN";
}

const char* SessionErrorPhaseName(SessionErrorPhase phase) {
  switch (phase) {
    case SessionErrorPhase::kConnect: return "connect";
    case SessionErrorPhase::kStart: return "start";
    case SessionErrorPhase::kStream: return "stream";
  }
  return "stream";
}

std::string SessionError::ToString() const {
  return std::string(StreamCodeName(code)) + " at " + SessionErrorPhaseName(phase) + ": " + message +
         (will_retry ? " (will retry)" : " (failed)");
}

bool StreamCodeIsPermanent(StreamCode code) {
  switch (code) {
    case StreamCode::kUnauthenticated:     // the token is unknown: the same token is refused again
    case StreamCode::kPermissionDenied:    // the token or session id belongs to another robot
    case StreamCode::kInvalidArgument:     // the options (robot id, threshold, codec) are refused
    case StreamCode::kFailedPrecondition:  // the SDK broke the protocol: it would break it again
    case StreamCode::kUnimplemented:       // the target does not serve pointcull.v1 at all
      return true;
    default:
      return false;
  }
}

}  // namespace pointcull
