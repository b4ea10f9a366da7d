// pointcull-health: exits 0 when the server at --target reports SERVING (Docker HEALTHCHECK,
// Kubernetes exec probes on clusters without native gRPC probes).
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "health/health_check.h"

namespace {
bool ReadFile(const char* path, std::string& out) {
  std::ifstream in(path);
  if (!in) return false;
  std::stringstream s;
  s << in.rdbuf();
  out = s.str();
  return true;
}
}  // namespace

int main(int argc, char** argv) {
  std::string target = "127.0.0.1:50051";
  std::string service;
  pointcull::health::ProbeTls tls;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--target") == 0 && has_value) {
      target = argv[++i];
    } else if (std::strcmp(argv[i], "--service") == 0 && has_value) {
      service = argv[++i];
    } else if (std::strcmp(argv[i], "--tls-ca") == 0 && has_value && ReadFile(argv[i + 1], tls.root_certs)) {
      ++i;
    } else if (std::strcmp(argv[i], "--tls-cert") == 0 && has_value && ReadFile(argv[i + 1], tls.cert_chain)) {
      ++i;
    } else if (std::strcmp(argv[i], "--tls-key") == 0 && has_value && ReadFile(argv[i + 1], tls.private_key)) {
      ++i;
    } else {
      std::cout << "usage: pointcull-health [--target host:port] [--service NAME]\n"
                   "                        [--tls-ca PEM [--tls-cert PEM --tls-key PEM]]\n"
                   "Exits 0 when the server reports SERVING; --tls-ca probes a server with TLS on\n"
                   "(its certificate must be valid for the --target host), --tls-cert/--tls-key\n"
                   "when it requires mutual TLS.\n";
      return std::strcmp(argv[i], "--help") == 0 ? 0 : 2;
    }
  }
  const auto serving = pointcull::health::CheckHealth(target, service, tls);
  switch (serving) {
    case pointcull::health::Serving::kServing: std::cout << "SERVING\n"; return 0;
    case pointcull::health::Serving::kNotServing: std::cout << "NOT_SERVING\n"; return 1;
    case pointcull::health::Serving::kUnreachable: std::cout << "UNREACHABLE\n"; return 1;
    case pointcull::health::Serving::kUnknown: break;
  }
  std::cout << "UNKNOWN\n";
  return 1;
}
