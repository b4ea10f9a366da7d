#ifndef POINTCULL_CLIENT_SDK_SESSION_WIRE_ERRORS_H_
#define POINTCULL_CLIENT_SDK_SESSION_WIRE_ERRORS_H_

// The wire's error and reason enums as the SDK's own, in one place the tests can reach (the
// server's direction is service/grpc/status_mapping.h).

#include "pointcull/session.h"
#include "pointcull/status.h"
#include "pointcull/v1/classifier.pb.h"

namespace pointcull::detail {

/// The SDK's ErrorCode of the same name. FRAME_ERROR_UNSPECIFIED (a server bug) and codes newer
/// than this SDK become kInternal: the frame failed on the server, for a reason this build cannot
/// name.
ErrorCode FrameErrorFromWire(v1::FrameErrorCode code);

ThresholdChangeReason ThresholdChangeReasonFromWire(v1::ThresholdChangeReason reason);

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_SESSION_WIRE_ERRORS_H_
