// pointcull-server: the cloud side. Parses flags/env, serves gRPC (and /metrics), and shuts down
// gracefully on SIGTERM or SIGINT within --shutdown-grace seconds.
#include <malloc.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <prometheus/registry.h>

#include "decode/decode_sandbox.h"
#include "pointcull/codec.h"
#include "pointcull/version.h"
#include "grpc/grpc_server.h"
#include "grpc/robot_auth.h"
#include "metrics/metrics_endpoint.h"
#include "server_config.h"

namespace {

int Run(int argc, char** argv) {
  // Frames allocate megabyte-sized buffers: keep them on the heap for reuse rather than mapping
  // and unmapping them per frame (page faults, and threads contending for the mm lock).
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  // Block the stop signals before any thread starts so only sigwait() below receives them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 1 && args[0] == "--version") {
    std::cout << "pointcull-server " << POINTCULL_VERSION_STRING << "\n";
    return 0;
  }
  if (args.size() == 2 && args[0] == "--hash-token") {
    // The token comes on stdin, not argv, to stay out of shell history and `ps`.
    std::string token;
    if (!std::getline(std::cin, token) || token.empty()) {
      std::cerr << "pointcull-server --hash-token ROBOT_ID: give the token on standard input\n";
      return 2;
    }
    std::cout << pointcull::service::RobotAuthenticator::TokenFileLine(args[1], token) << "\n";
    return 0;
  }
  auto config = pointcull::service::ParseServerConfig(args, [](const char* n) { return std::getenv(n); });
  if (!config.ok()) {
    std::cerr << "pointcull-server: " << config.status().message()
              << "\nrun 'pointcull-server --help' for the flags\n";
    return 2;
  }
  if (config->show_help) {
    std::cout << pointcull::service::ServerUsage();
    return 0;
  }

  // Before the first thread (the metrics endpoint's): helpers then fork from a small clean copy.
  if (pointcull::Status launcher = pointcull::sandbox::StartDecoderLauncher(); !launcher.ok()) {
    std::cerr << "pointcull-server: " << launcher.message() << "; decoder helpers fork from the server\n";
  }

  auto registry = std::make_shared<prometheus::Registry>();
  pointcull::service::ServerMetrics metrics(registry);
  std::unique_ptr<pointcull::service::MetricsEndpoint> endpoint;
  if (!config->metrics_listen.empty()) {
    auto started = pointcull::service::MetricsEndpoint::Start(config->metrics_listen, registry);
    if (!started.ok()) {
      std::cerr << "pointcull-server: " << started.status().message() << "\n";
      return 1;
    }
    endpoint = std::move(started).value();
  }

  std::cout << "pointcull-server " << POINTCULL_VERSION_STRING << " configuration:";
  for (const std::string& line : pointcull::service::EffectiveConfiguration(*config)) std::cout << " " << line;
  std::cout << std::endl;
  auto server = pointcull::service::GrpcServer::Start(*config, &metrics);
  if (!server.ok()) {
    std::cerr << "pointcull-server: " << server.status().message() << "\n";
    return 1;
  }
  std::cout << "pointcull-server listening on port " << (*server)->port();
  if (endpoint != nullptr) std::cout << ", metrics on port " << endpoint->port();
  std::cout << std::endl;
  if (!config->port_file.empty()) {
    // Written then renamed, so a reader never sees a half-written port.
    const std::string tmp = config->port_file + ".tmp";
    // Line 1: the gRPC port (what every reader takes); line 2, when metrics are served: "metrics
    // PORT", the port --metrics-listen bound (so ":0" is usable too).
    std::ofstream out(tmp);
    out << (*server)->port() << "\n";
    if (endpoint != nullptr && endpoint->port() > 0) out << "metrics " << endpoint->port() << "\n";
    out.close();
    std::rename(tmp.c_str(), config->port_file.c_str());
  }

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  std::cout << "pointcull-server: signal " << signal_number << ", shutting down (grace "
            << config->shutdown_grace_seconds << " s)" << std::endl;
  (*server)->Shutdown(std::chrono::milliseconds(
      static_cast<long long>(config->shutdown_grace_seconds * 1000.0)));
  (*server)->Wait();
  std::cout << "pointcull-server: stopped" << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return Run(argc, argv); }
