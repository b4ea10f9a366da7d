#ifndef POINTCULL_TOOLS_HEALTH_HEALTH_CHECK_H_
#define POINTCULL_TOOLS_HEALTH_HEALTH_CHECK_H_

#include <chrono>
#include <string>

namespace pointcull::health {

enum class Serving { kUnknown = 0, kServing = 1, kNotServing = 2, kUnreachable = -1 };

/// Calls grpc.health.v1.Health/Check on `address` for `service` ("" = the whole server) through a
/// generic stub, so no generated health stubs are needed. Used by the Docker HEALTHCHECK probe and
/// the tests.
Serving CheckHealth(const std::string& address, const std::string& service,
                    std::chrono::milliseconds timeout = std::chrono::seconds(5));

/// PEM texts for probing a server with TLS on (--tls-cert); the certificate and key only when it
/// requires mutual TLS. Empty root_certs = plaintext.
struct ProbeTls {
  std::string root_certs, cert_chain, private_key;
};
Serving CheckHealth(const std::string& address, const std::string& service, const ProbeTls& tls,
                    std::chrono::milliseconds timeout = std::chrono::seconds(5));

}  // namespace pointcull::health

#endif  // POINTCULL_TOOLS_HEALTH_HEALTH_CHECK_H_
