#ifndef POINTCULL_CLIENT_SDK_SESSION_WIRE_CONVERSIONS_H_
#define POINTCULL_CLIENT_SDK_SESSION_WIRE_CONVERSIONS_H_

// The session's messages to and from the wire's types, in one place the tests can reach (the
// server's direction is service/grpc/status_mapping.h). Not public API.

#include <chrono>

#include "pointcull/cull_policy.h"
#include "pointcull/session.h"
#include "pointcull/status.h"
#include "pointcull/v1/classifier.pb.h"

namespace pointcull::detail {

/// The SDK's ErrorCode of the same name. FRAME_ERROR_UNSPECIFIED (a server bug) and codes newer
/// than this SDK become kInternal: the frame failed on the server, for a reason this build cannot
/// name.
ErrorCode FrameErrorFromWire(v1::FrameErrorCode code);
ThresholdChangeReason ThresholdChangeReasonFromWire(v1::ThresholdChangeReason reason);
SessionLimits FromWire(const v1::ServerLimits& limits);
/// A result as the robot sees it; the latency fields are the session's to fill.
FrameResultInfo FromWire(const v1::FrameResult& result);
v1::CullMode ToWire(CullMode mode);
/// `wall` as the wire's Timestamp (whose nanos are never negative).
void SetWallTime(std::chrono::system_clock::time_point wall, google::protobuf::Timestamp* out);
/// The inverse of SetWallTime, for a Timestamp the server echoes (any Timestamp: out-of-range
/// fields are clamped, never overflowed).
std::chrono::system_clock::time_point WallTimeFromWire(const google::protobuf::Timestamp& t);

/// `steady` on the system clock (the wire carries wall-clock time). The system clock is read between
/// two steady readings and the pair is taken only when they lie close together: a thread descheduled
/// between its two clock reads would otherwise shift the capture time by as long as it slept (seen:
/// 0.38 s on a loaded machine under ThreadSanitizer).
std::chrono::system_clock::time_point WallTimeOf(std::chrono::steady_clock::time_point steady);

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_SESSION_WIRE_CONVERSIONS_H_
