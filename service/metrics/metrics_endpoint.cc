#include "metrics/metrics_endpoint.h"

#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/registry.h>

#include <exception>
#include <vector>

#include "pointcull/version.h"

namespace pointcull::service {

struct MetricsEndpoint::Impl {
  std::shared_ptr<prometheus::Registry> registry;
  std::unique_ptr<prometheus::Exposer> exposer;
};

MetricsEndpoint::MetricsEndpoint(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MetricsEndpoint::~MetricsEndpoint() = default;

Result<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(
    const std::string& address, std::shared_ptr<prometheus::Registry> registry) {
  auto impl = std::make_unique<Impl>();
  impl->registry = std::move(registry);
  try {
    impl->exposer = std::make_unique<prometheus::Exposer>(address);
  } catch (const std::exception& e) {
    return Status(ErrorCode::kIo, "cannot serve metrics on " + address + ": " + e.what());
  }
  prometheus::BuildGauge()
      .Name("pointcull_build_info")
      .Help("PointCull server build; the value is always 1")
      .Register(*impl->registry)
      .Add({{"version", POINTCULL_VERSION_STRING}})
      .Set(1);
  impl->exposer->RegisterCollectable(impl->registry);
  return std::unique_ptr<MetricsEndpoint>(new MetricsEndpoint(std::move(impl)));
}

int MetricsEndpoint::port() const {
  const std::vector<int> ports = impl_->exposer->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

}  // namespace pointcull::service
