#ifndef POINTCULL_SERVICE_GRPC_REFLECTION_V1_H_
#define POINTCULL_SERVICE_GRPC_REFLECTION_V1_H_

// gRPC server reflection v1 (grpc.reflection.v1.ServerReflection), beside the v1alpha service
// that Debian's gRPC 1.51 provides: grpcurl and newer clients ask v1 first. Answers from the
// descriptors linked into this binary (protobuf's generated pool), as v1alpha does.

#include <string>
#include <vector>

#include "grpc/reflection/v1/reflection.grpc.pb.h"

namespace pointcull::service {

class ReflectionV1Service final : public grpc::reflection::v1::ServerReflection::Service {
 public:
  /// `services`: the fully qualified names list_services answers with.
  explicit ReflectionV1Service(std::vector<std::string> services) : services_(std::move(services)) {}

  grpc::Status ServerReflectionInfo(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<grpc::reflection::v1::ServerReflectionResponse,
                               grpc::reflection::v1::ServerReflectionRequest>* stream) override;

 private:
  std::vector<std::string> services_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_REFLECTION_V1_H_
