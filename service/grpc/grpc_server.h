#ifndef POINTCULL_SERVICE_GRPC_GRPC_SERVER_H_
#define POINTCULL_SERVICE_GRPC_GRPC_SERVER_H_

#include <absl/status/statusor.h>

#include <chrono>
#include <memory>

#include "core/model_store.h"
#include "logging/event_log.h"
#include "metrics/server_metrics.h"
#include "server_config.h"

namespace pointcull::service {

/// The gRPC front end: ClassifierService on the callback API, grpc.health.v1 and server
/// reflection, with the worker pool and frame processor behind it.
/// Thread-safety: Shutdown() and Wait() may be called from any thread, each once.
class GrpcServer {
 public:
  /// Binds config.listen_address and starts serving. UNAVAILABLE if the address cannot be bound.
  /// `metrics` and `log` may be null; they must outlive the server. With config.model_watch_seconds
  /// and a model file, a thread checks the file that often and reloads it when it changed.
  static absl::StatusOr<std::unique_ptr<GrpcServer>> Start(const ServerConfig& config,
                                                           ServerMetrics* metrics = nullptr,
                                                           const EventLog* log = nullptr);
  ~GrpcServer();

  /// The bound port (the chosen one when the address asked for port 0).
  int port() const;
  /// Marks the server NOT_SERVING, stops accepting streams, gives open streams `grace` to end by
  /// themselves, then cancels the rest and drains the worker pool.
  void Shutdown(std::chrono::milliseconds grace);
  /// Blocks until the server has shut down.
  void Wait();
  /// Reads the model file again (SIGHUP, or the watch when it changed: `trigger` says which, for
  /// the log). New sessions get the new model, open ones keep theirs; a file that does not parse
  /// and check completely leaves the old one serving. Logged and counted
  /// (pointcull_model_reloads_total). Thread-safety: any thread; reloads run one at a time.
  ModelReload ReloadModel(std::string_view trigger = "sighup");
  const std::string& replica_id() const;

 private:
  void StartModelWatch(double interval_seconds);
  void StartSaturationWatch();
  // Stops the model watch and the saturation watch (before a shutdown touches health).
  void StopBackgroundThreads();
  struct Impl;
  explicit GrpcServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_GRPC_SERVER_H_
