// pointcull-server: the cloud side. Parses flags/env, serves gRPC (and /metrics), reloads its
// model on SIGHUP, and shuts down gracefully on SIGTERM or SIGINT within --shutdown-grace seconds.
// Its log goes to standard error, one event per line (--log-format text|json).
#include <grpc/support/log.h>
#include <malloc.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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
#include "logging/event_log.h"
#include "metrics/metrics_endpoint.h"
#include "server_config.h"

namespace {

using pointcull::service::EventLog;
using pointcull::service::LogField;
using pointcull::service::LogLevel;

// The process's log, for the sinks that are plain functions (gRPC's and the sandbox's); null
// before and after Run() owns one (gRPC's threads may still log while the process ends).
std::atomic<const EventLog*> process_log{nullptr};

// gRPC's own messages join the log as events, so a JSON log stays one object per line.
void GrpcLogToEventLog(gpr_log_func_args* args) {
  const LogLevel level = args->severity == GPR_LOG_SEVERITY_ERROR ? LogLevel::kError
                         : args->severity == GPR_LOG_SEVERITY_INFO ? LogLevel::kInfo
                                                                  : LogLevel::kDebug;
  const EventLog* log = process_log.load();
  if (log == nullptr || !log->Enabled(level)) return;
  log->Write(level, "grpc", {{"message", args->message}, {"file", args->file}, {"line", args->line}});
}

void SandboxWarningToEventLog(const std::string& message) {
  if (const EventLog* log = process_log.load()) log->Write(LogLevel::kWarning, "decoder_sandbox", {{"message", message}});
}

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
  sigaddset(&stop_signals, SIGHUP);  // reload the model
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
  // Choice flags: the parser has checked the names already.
  const EventLog log(pointcull::service::ParseLogFormat(config->log_format).value_or(pointcull::service::LogFormat::kText),
                     pointcull::service::ParseLogLevel(config->log_level).value_or(LogLevel::kInfo));
  process_log = &log;
  gpr_set_log_function(&GrpcLogToEventLog);
  pointcull::sandbox::SetWarningSink(&SandboxWarningToEventLog);

  // Before the first thread (the metrics endpoint's): helpers then fork from a small clean copy.
  if (pointcull::Status launcher = pointcull::sandbox::StartDecoderLauncher(); !launcher.ok()) {
    log.Write(LogLevel::kWarning, "decoder_sandbox",
              {{"message", launcher.message() + "; decoder helpers fork from the server"}});
  }

  auto registry = std::make_shared<prometheus::Registry>();
  pointcull::service::ServerMetrics metrics(registry);
  std::unique_ptr<pointcull::service::MetricsEndpoint> endpoint;
  if (!config->metrics_listen.empty()) {
    auto started = pointcull::service::MetricsEndpoint::Start(config->metrics_listen, registry);
    if (!started.ok()) {
      log.Write(LogLevel::kError, "start_failed", {{"reason", started.status().message()}});
      return 1;
    }
    endpoint = std::move(started).value();
  }

  // Every flag's value (secrets redacted), so an operator sees what a replica runs with.
  std::vector<std::pair<std::string, std::string>> flags;
  for (const std::string& line : pointcull::service::EffectiveConfiguration(*config)) {
    const std::size_t eq = line.find('=');
    flags.emplace_back(line.substr(0, eq), eq == std::string::npos ? std::string() : line.substr(eq + 1));
  }
  log.Write(LogLevel::kInfo, "configuration", {{"replica", pointcull::service::ReplicaName(*config)},
                                               {"version", POINTCULL_VERSION_STRING}, {"config", std::move(flags)}});
  auto server = pointcull::service::GrpcServer::Start(*config, &metrics, &log);
  if (!server.ok()) {
    log.Write(LogLevel::kError, "start_failed", {{"reason", std::string(server.status().message())}});
    return 1;
  }
  std::vector<LogField> listening = {{"replica", (*server)->replica_id()}, {"port", (*server)->port()}};
  if (endpoint != nullptr) listening.emplace_back("metrics_port", endpoint->port());
  log.Write(LogLevel::kInfo, "listening", listening);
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
  for (;;) {
    sigwait(&stop_signals, &signal_number);
    if (signal_number != SIGHUP) break;
    (void)(*server)->ReloadModel("sighup");  // logged and counted there; a bad file keeps the old model
  }
  log.Write(LogLevel::kInfo, "shutting_down", {{"replica", (*server)->replica_id()}, {"signal", strsignal(signal_number)},
                                               {"grace_seconds", config->shutdown_grace_seconds}});
  (*server)->Shutdown(std::chrono::milliseconds(
      static_cast<long long>(config->shutdown_grace_seconds * 1000.0)));
  (*server)->Wait();
  log.Write(LogLevel::kInfo, "stopped", {{"replica", (*server)->replica_id()}});
  pointcull::sandbox::SetWarningSink(nullptr);
  process_log = nullptr;  // gRPC keeps the function, which then drops what it is given
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return Run(argc, argv); }
