#ifndef POINTCULL_SERVICE_METRICS_METRICS_ENDPOINT_H_
#define POINTCULL_SERVICE_METRICS_METRICS_ENDPOINT_H_

#include <memory>
#include <string>

namespace prometheus {
class Registry;
}

#include "pointcull/status.h"

namespace pointcull::service {

/// The Prometheus /metrics endpoint and the registry behind it. main() alone owns it.
/// Thread-safety: construct and destroy on one thread; serving happens on its own threads.
class MetricsEndpoint {
 public:
  /// Binds `address` (host:port), serves `registry` and adds pointcull_build_info to it.
  static Result<std::unique_ptr<MetricsEndpoint>> Start(const std::string& address,
                                                        std::shared_ptr<prometheus::Registry> registry);
  ~MetricsEndpoint();
  /// The port it listens on (the one the system chose for a ":0" address).
  int port() const;

 private:
  struct Impl;
  explicit MetricsEndpoint(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_METRICS_METRICS_ENDPOINT_H_
