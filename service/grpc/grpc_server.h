#ifndef POINTCULL_SERVICE_GRPC_GRPC_SERVER_H_
#define POINTCULL_SERVICE_GRPC_GRPC_SERVER_H_

#include <absl/status/statusor.h>

#include <chrono>
#include <memory>

#include "metrics/server_metrics.h"
#include "server_config.h"

namespace pointcull::service {

/// The gRPC front end: ClassifierService on the callback API, grpc.health.v1 and server
/// reflection, with the worker pool and frame processor behind it.
/// Thread-safety: Shutdown() and Wait() may be called from any thread, each once.
class GrpcServer {
 public:
  /// Binds config.listen_address and starts serving. UNAVAILABLE if the address cannot be bound.
  /// `metrics` may be null; it must outlive the server.
  static absl::StatusOr<std::unique_ptr<GrpcServer>> Start(const ServerConfig& config,
                                                           ServerMetrics* metrics = nullptr);
  ~GrpcServer();

  /// The bound port (the chosen one when the address asked for port 0).
  int port() const;
  /// Marks the server NOT_SERVING, stops accepting streams, gives open streams `grace` to end by
  /// themselves, then cancels the rest and drains the worker pool.
  void Shutdown(std::chrono::milliseconds grace);
  /// Blocks until the server has shut down.
  void Wait();

 private:
  struct Impl;
  explicit GrpcServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_GRPC_SERVER_H_
