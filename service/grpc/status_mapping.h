#ifndef POINTCULL_SERVICE_GRPC_STATUS_MAPPING_H_
#define POINTCULL_SERVICE_GRPC_STATUS_MAPPING_H_

#include <absl/status/status.h>
#include <grpcpp/support/status.h>

#include "pointcull/status.h"
#include "pointcull/v1/classifier.pb.h"

namespace pointcull::service {

/// The one place an absl::Status (codes equal gRPC's) becomes a grpc::Status.
grpc::Status ToGrpcStatus(const absl::Status& status);

/// The one place an SDK frame error becomes the wire's FrameErrorCode.
v1::FrameErrorCode ToFrameErrorCode(ErrorCode code);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_STATUS_MAPPING_H_
