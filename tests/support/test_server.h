#ifndef POINTCULL_TESTS_SUPPORT_TEST_SERVER_H_
#define POINTCULL_TESTS_SUPPORT_TEST_SERVER_H_

// A real pointcull GrpcServer on 127.0.0.1:0 and a real channel to it, for integration tests.

#include <grpcpp/grpcpp.h>

#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/v1/classifier.grpc.pb.h"
#include "grpc/grpc_server.h"
#include "server_config.h"

namespace pointcull::testing {

/// A TCP port on 127.0.0.1 that was free a moment ago (for servers that must be restarted on the
/// same port, and for endpoints that cannot report the port they bound).
int FreeLoopbackPort();

class TestServer {
 public:
  explicit TestServer(service::ServerConfig config = DefaultConfig(),
                      service::ServerMetrics* metrics = nullptr);
  ~TestServer();

  static service::ServerConfig DefaultConfig();
  std::string address() const { return "127.0.0.1:" + std::to_string(server_->port()); }
  std::unique_ptr<v1::ClassifierService::Stub> NewStub() const;
  service::GrpcServer& server() { return *server_; }

 private:
  std::unique_ptr<service::GrpcServer> server_;
};

/// One client stream with blocking helpers.
class TestStream {
 public:
  /// `bearer_token`, when set, goes out as "authorization: Bearer <token>".
  explicit TestStream(v1::ClassifierService::Stub& stub, const std::string& bearer_token = "");
  ~TestStream();

  bool Write(const v1::StreamRequest& request) { return stream_->Write(request); }
  /// Reads the next response; false when the stream has ended.
  bool Read(v1::StreamResponse* response) { return stream_->Read(response); }
  /// Reads, skipping threshold updates, until a FrameResult; false when the stream ended first.
  bool ReadResult(v1::FrameResult* result);
  /// Half-closes, drains what is left, and returns the final status.
  grpc::Status Finish();

  /// Sends a SessionStart for `robot_id` and reads SessionAccepted.
  bool Start(const std::string& robot_id, v1::SessionAccepted* accepted = nullptr);
  /// Sends one frame.
  bool SendFrame(std::uint64_t sequence, Codec codec, const std::vector<std::uint8_t>& payload,
                 std::uint32_t point_count, const std::optional<std::array<float, 4>>& support_plane = std::nullopt);

 private:
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::StreamRequest, v1::StreamResponse>> stream_;
  bool finished_ = false;
};

/// A frame request as a robot sends it: sequence, codec, payload and its point count (and a support
/// plane when given); a test sets any other field on its frame before writing it.
v1::StreamRequest FrameRequest(std::uint64_t sequence, Codec codec, const std::vector<std::uint8_t>& payload,
                               std::uint32_t point_count,
                               const std::optional<std::array<float, 4>>& support_plane = std::nullopt);

/// Opens sessions for `robot` until one is admitted (and ends it) or `within` passes: true when one
/// was admitted and its stream then ended OK. For waiting until a limit frees a robot's place.
bool AdmittedWithin(v1::ClassifierService::Stub& stub, const std::string& robot, std::chrono::milliseconds within);

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_TEST_SERVER_H_
