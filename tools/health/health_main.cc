// pointcull-health: exits 0 when the server at --target reports SERVING (Docker HEALTHCHECK,
// Kubernetes exec probes on clusters without native gRPC probes).
#include <cstring>
#include <iostream>
#include <string>

#include "tools/health/health_check.h"

int main(int argc, char** argv) {
  std::string target = "127.0.0.1:50051";
  std::string service;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--target") == 0 && i + 1 < argc) {
      target = argv[++i];
    } else if (std::strcmp(argv[i], "--service") == 0 && i + 1 < argc) {
      service = argv[++i];
    } else {
      std::cout << "usage: pointcull-health [--target host:port] [--service NAME]\n";
      return std::strcmp(argv[i], "--help") == 0 ? 0 : 2;
    }
  }
  const auto serving = pointcull::health::CheckHealth(target, service);
  switch (serving) {
    case pointcull::health::Serving::kServing: std::cout << "SERVING\n"; return 0;
    case pointcull::health::Serving::kNotServing: std::cout << "NOT_SERVING\n"; return 1;
    case pointcull::health::Serving::kUnreachable: std::cout << "UNREACHABLE\n"; return 1;
    case pointcull::health::Serving::kUnknown: break;
  }
  std::cout << "UNKNOWN\n";
  return 1;
}
