// pointcull-health: exits 0 when the server at --target reports SERVING (Docker HEALTHCHECK,
// Kubernetes exec probes on clusters without native gRPC probes).
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "flags/flag_table.h"
#include "health/health_check.h"

namespace {

// An empty path is a PEM not given; true unless a given file cannot be read.
bool ReadPem(const std::string& path, std::string& out) {
  if (path.empty()) return true;
  std::ifstream in(path);
  if (!in) return false;
  std::stringstream s;
  s << in.rdbuf();
  out = s.str();
  return true;
}

constexpr const char* kAbout =
    "usage: pointcull-health [--target host:port] [--service NAME]\n"
    "                        [--tls-ca PEM [--tls-cert PEM --tls-key PEM]]\n"
    "Exits 0 when the server reports SERVING; --tls-ca probes a server with TLS on\n"
    "(its certificate must be valid for the --target host), --tls-cert/--tls-key\n"
    "when it requires mutual TLS.\n";

}  // namespace

int main(int argc, char** argv) {
  std::string target = "127.0.0.1:50051";
  std::string service;
  std::string ca_file, cert_file, key_file;
  pointcull::flags::FlagTable flags("pointcull-health", kAbout);
  flags.String("target", &target, "server address").ValueName("HOST:PORT");
  flags.String("service", &service, "grpc.health.v1 service name to ask about (empty = the server)")
      .ValueName("NAME");
  flags.String("tls-ca", &ca_file, "PEM CA certificate: probe over TLS").ValueName("PEM");
  flags.String("tls-cert", &cert_file, "PEM client certificate chain, for mutual TLS").ValueName("PEM");
  flags.String("tls-key", &key_file, "PEM private key of --tls-cert").ValueName("PEM");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return *exit_code;
  pointcull::health::ProbeTls tls;
  if (!ReadPem(ca_file, tls.root_certs)) return flags.UsageError("--tls-ca: cannot read '" + ca_file + "'");
  if (!ReadPem(cert_file, tls.cert_chain)) return flags.UsageError("--tls-cert: cannot read '" + cert_file + "'");
  if (!ReadPem(key_file, tls.private_key)) return flags.UsageError("--tls-key: cannot read '" + key_file + "'");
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
