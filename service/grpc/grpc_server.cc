#include "grpc/grpc_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <unistd.h>

#include <condition_variable>
#include <optional>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "pointcull_internal/tsan_handoff.h"
#include "core/frame_pipeline.h"
#include "core/frame_processor.h"
#include "core/svm_classifier.h"
#include "core/model_store.h"
#include "pointcull/trace_context.h"
#include "core/worker_pool.h"
#include "grpc/reflection_v1.h"
#include "grpc/service_context.h"
#include "grpc/stream_reactor.h"

namespace pointcull::service {
namespace {

class ClassifierService final : public v1::ClassifierService::CallbackService {
 public:
  explicit ClassifierService(const ServiceContext& context) : context_(context) {}

  grpc::ServerBidiReactor<v1::StreamRequest, v1::StreamResponse>* Stream(
      grpc::CallbackServerContext* context) override {
    detail::TsanTakeover(this);  // GrpcServer::Start's handoff: the server's state, built before it started
    StreamPeer peer;
    const auto& metadata = context->client_metadata();
    const auto values = metadata.equal_range("authorization");
    for (auto it = values.first; it != values.second; ++it) peer.authorization.emplace_back(it->second.data(), it->second.size());
    peer.peer = context->peer();
    // W3C Trace Context: continue the robot's trace (a span of our own under its span), or start
    // one; either way the robot learns it from the initial metadata.
    std::optional<TraceContext> robot_trace;
    if (const auto tp = metadata.find("traceparent"); tp != metadata.end()) {
      robot_trace = TraceContext::Parse(std::string_view(tp->second.data(), tp->second.size()));
    }
    peer.trace = robot_trace ? robot_trace->Child() : TraceContext::New();
    context->AddInitialMetadata("traceparent", peer.trace.ToHeader());
    return new StreamReactor(context_, std::move(peer));
  }

 private:
  const ServiceContext& context_;
};

FrameProcessorOptions ProcessorOptions(const ServerConfig& config) {
  FrameProcessorOptions o;
  o.limits.max_points = config.max_points_per_frame;
  o.limits.max_payload_bytes = config.max_message_bytes;
  o.limits.max_expansion_ratio = config.max_expansion_ratio;
  o.sandbox.draco_timeout_ms = config.draco_timeout_ms;
  o.sandbox.pcl_octree_timeout_ms = config.pcl_octree_timeout_ms;
  o.sandbox.idle_helpers = config.decoder_helpers;
  o.codecs = config.codecs;
  return o;
}

PipelineOptions PipelineFromConfig(const ServerConfig& config) {
  PipelineOptions o;
  o.max_frame_voxels = config.max_frame_voxels;
  o.max_unfiltered_voxels = config.max_unfiltered_voxels;
  return o;
}

int WorkerCount(const ServerConfig& config) {
  if (config.worker_threads > 0) return config.worker_threads;
  return static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
}

}  // namespace

struct GrpcServer::Impl {
  Impl(const ServerConfig& config, std::unique_ptr<ModelStore> model_store)
      : models(std::move(model_store)),
        // No classifier of the pipeline's own: every session brings the model it was accepted with.
        pipeline(PipelineFromConfig(config), nullptr),
        processor(ProcessorOptions(config), &pipeline),
        waiting(config.max_waiting_frames > 0
                    ? config.max_waiting_frames
                    : std::max(256U, 64U * static_cast<std::uint32_t>(WorkerCount(config))),
                std::chrono::milliseconds(config.queue_budget_ms)),
        pool(WorkerCount(config), [] { SvmClassifier::SingleThreadedKernels(); }) {
    context.config = config;
    context.replica_id = ReplicaName(config);
    context.models = models.get();
    context.policy = ThresholdPolicyConfig{config.threshold_delta, config.threshold_initial,
                                           config.threshold_max};
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", config.max_frames_per_second);
    context.rate_limited_message = std::string("over this session's limit of ") + limit + " frames/s: not processed";
    context.over_budget_message = std::to_string(config.queue_budget_ms) + " ms budget: not processed";
    context.waiting = &waiting;
    context.pipeline = pipeline.options();
    context.processor = &processor;
    context.pool = &pool;
    context.sessions = &sessions;
  }

  // Declaration order is destruction order in reverse: the server goes first, then the pool
  // (which drains tasks still holding reactors), then what they used.
  std::unique_ptr<ModelStore> models;
  RobotAuthenticator auth;
  FramePipeline pipeline;
  FrameProcessor processor;
  ServiceContext context;
  WaitingFrames waiting;  // before the pool: the tasks it drains at its end still count frames out
  WorkerPool pool;
  SessionRegistry sessions;
  std::unique_ptr<ClassifierService> service;
  std::unique_ptr<ReflectionV1Service> reflection_v1;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  std::once_flag shutdown_once;
  ServerMetrics* metrics = nullptr;
  const EventLog* log = nullptr;
  // Background threads: --model-watch's check of the model file, and the saturation watch. They
  // stop (watch_stop) before the server shuts down.
  std::mutex watch_mu;
  std::condition_variable watch_wake;
  bool watch_stop = false;
  std::thread watcher;
  std::thread saturation;
};

GrpcServer::GrpcServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

GrpcServer::~GrpcServer() {
  Shutdown(std::chrono::milliseconds(0));
  StopBackgroundThreads();
  impl_->server->Wait();
  // Every stream's OnDone has run (gRPC calls them before its Wait returns), and an OnDone's
  // Remove from the registry is the last time it touches this server (stream_reactor.cc). Taking
  // the registry's lock once more puts those Removes before the members below are destroyed, in
  // the order ThreadSanitizer can see: gRPC's own wait for the OnDones is inside its library.
  impl_->sessions.WaitEmpty(std::chrono::steady_clock::now());
}

namespace {

absl::StatusOr<std::string> ReadWholeFile(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) return absl::FailedPreconditionError(std::string("cannot read ") + what + " " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

absl::StatusOr<std::string> ReadPem(const std::string& path, const char* what) {
  auto text = ReadWholeFile(path, what);
  if (text.ok() && text->find("-----BEGIN") == std::string::npos) {
    return absl::FailedPreconditionError(std::string(what) + " " + path + " is not PEM");
  }
  return text;
}

// Robot tokens from --auth-tokens (a file) and --auth-tokens-inline (';'-separated lines).
absl::StatusOr<RobotAuthenticator> LoadAuthenticator(const ServerConfig& config) {
  std::string tokens;
  if (!config.auth_tokens_file.empty()) {
    auto file = ReadWholeFile(config.auth_tokens_file, "the token file");
    if (!file.ok()) return file.status();
    tokens = *file;
  }
  std::string inline_tokens = config.auth_tokens_inline;
  std::replace(inline_tokens.begin(), inline_tokens.end(), ';', '\n');
  tokens += "\n" + inline_tokens;
  auto auth = RobotAuthenticator::Create(tokens, config.session_key);
  if (!auth.ok()) return absl::InvalidArgumentError(auth.status().message());
  if ((!config.auth_tokens_file.empty() || !config.auth_tokens_inline.empty()) && !auth->tokens_enabled()) {
    return absl::InvalidArgumentError("--auth-tokens / --auth-tokens-inline list no robot");
  }
  return std::move(auth).value();
}

// A duration flag as a gRPC millisecond channel argument (an int).
int ChannelMillis(double seconds) { return static_cast<int>(std::clamp(seconds * 1000.0, 1.0, 2e9)); }

// Plaintext, TLS, or mutual TLS (robots' certificates required and verified against the CA).
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const ServerConfig& config) {
  if (config.tls_cert_file.empty() && config.tls_key_file.empty()) {
    if (!config.tls_client_ca_file.empty()) {
      return absl::InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key");
    }
    return grpc::InsecureServerCredentials();
  }
  if (config.tls_cert_file.empty() || config.tls_key_file.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key go together");
  }
  auto cert = ReadPem(config.tls_cert_file, "TLS certificate");
  if (!cert.ok()) return cert.status();
  auto key = ReadPem(config.tls_key_file, "TLS key");
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back({*key, *cert});
  if (!config.tls_client_ca_file.empty()) {
    auto ca = ReadPem(config.tls_client_ca_file, "TLS client CA");
    if (!ca.ok()) return ca.status();
    options.pem_root_certs = *ca;
    options.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(options);
}

}  // namespace

absl::StatusOr<std::unique_ptr<GrpcServer>> GrpcServer::Start(const ServerConfig& config,
                                                            ServerMetrics* metrics, const EventLog* log) {
  auto models = ModelStore::Open(config.model_path);
  if (!models.ok()) {
    return absl::FailedPreconditionError("cannot use model " +
                                         (config.model_path.empty() ? std::string(kBuiltInModelSource)
                                                                    : config.model_path) +
                                         ": " + models.status().message());
  }
  auto auth = LoadAuthenticator(config);
  if (!auth.ok()) return auth.status();
  auto impl = std::make_unique<Impl>(config, std::move(models).value());
  impl->auth = std::move(auth).value();
  impl->context.auth = &impl->auth;
  impl->context.metrics = metrics;
  impl->context.log = log;
  impl->metrics = metrics;
  impl->log = log;
  const std::shared_ptr<const SvmClassifier> model = impl->models->Current();
  if (metrics != nullptr) metrics->SetModel(model->model_id(), model->version());
  impl->service = std::make_unique<ClassifierService>(impl->context);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  auto credentials = ServerCredentials(config);
  if (!credentials.ok()) return credentials.status();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen_address, *credentials, &impl->port);
  builder.RegisterService(impl->service.get());
  // Reflection v1 beside gRPC's v1alpha (the plugin above): grpcurl and newer clients ask v1 first.
  impl->reflection_v1 = std::make_unique<ReflectionV1Service>(std::vector<std::string>{
      "pointcull.v1.ClassifierService", "grpc.health.v1.Health", "grpc.reflection.v1.ServerReflection",
      "grpc.reflection.v1alpha.ServerReflection"});
  builder.RegisterService(impl->reflection_v1.get());
  builder.SetMaxReceiveMessageSize(static_cast<int>(config.max_message_bytes));
  // Robots ping every few seconds to notice dead links, also while they cull every frame and send
  // no data. gRPC's default (one ping per 5 minutes without data, two strikes) would answer them
  // with GOAWAY and break every idle session; accept pings down to once a second.
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 1000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 0);
  // And the server pings too: a half-open connection (the robot gone without a FIN) is found and
  // closed, which ends its stream and releases the session.
  if (config.keepalive_time_seconds > 0) {
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, ChannelMillis(config.keepalive_time_seconds));
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, ChannelMillis(config.keepalive_timeout_seconds));
  }
  builder.SetMaxSendMessageSize(16 << 20);
  if (config.max_connection_age_seconds > 0) {
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS, ChannelMillis(config.max_connection_age_seconds));
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                               ChannelMillis(config.max_connection_age_grace_seconds));
  }
  // From here gRPC's threads call Stream(): everything above happens before, by gRPC's start,
  // which is inside its (uninstrumented) library; stated for ThreadSanitizer (tsan_handoff.h).
  // gRPC's threads may be older than this server (a process that runs several, as the tests do).
  detail::TsanHandoff(impl->service.get());
  impl->server = builder.BuildAndStart();
  if (!impl->server || impl->port == 0) {
    return absl::UnavailableError("cannot listen on " + config.listen_address);
  }
  if (auto* health = impl->server->GetHealthCheckService()) {
    health->SetServingStatus(true);
    health->SetServingStatus(v1::ClassifierService::service_full_name(), true);
  }
  if (log != nullptr) {
    log->Write(LogLevel::kInfo, "model_loaded", {{"replica", impl->context.replica_id}, {"source", impl->models->source()},
                                                 {"model_id", model->model_id()}, {"version", model->version()},
                                                 {"labels", static_cast<unsigned long>(model->labels().size())}});
  }
  std::unique_ptr<GrpcServer> server(new GrpcServer(std::move(impl)));
  if (config.model_watch_seconds > 0 && !config.model_path.empty()) server->StartModelWatch(config.model_watch_seconds);
  server->StartSaturationWatch();
  return server;
}

int GrpcServer::port() const { return impl_->port; }

const std::string& GrpcServer::replica_id() const { return impl_->context.replica_id; }

ModelReload GrpcServer::ReloadModel(std::string_view trigger) {
  ModelReload r = impl_->models->Reload();
  if (impl_->metrics != nullptr) {
    impl_->metrics->ModelReloaded(r.ok);
    if (r.ok) impl_->metrics->SetModel(r.current->model_id(), r.current->version());
  }
  if (impl_->log != nullptr) {
    if (r.ok) {
      impl_->log->Write(LogLevel::kInfo, "model_reloaded",
                        {{"replica", impl_->context.replica_id}, {"trigger", trigger}, {"source", impl_->models->source()},
                         {"model_id", r.current->model_id()}, {"version", r.current->version()},
                         {"previous_model_id", r.previous->model_id()}});
    } else {
      impl_->log->Write(LogLevel::kError, "model_reload_failed",
                        {{"replica", impl_->context.replica_id}, {"trigger", trigger}, {"source", impl_->models->source()},
                         {"reason", r.error.message()}, {"serving_model_id", r.current->model_id()}});
    }
  }
  return r;
}

void GrpcServer::StartModelWatch(double interval_seconds) {
  const auto interval = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::duration<double>(std::max(interval_seconds, 0.05)));
  // Compared with the version the store last read, not with what this thread first sees: a file
  // replaced while the server started (before this thread's first look) is still a change.
  impl_->watcher = std::thread([this, interval] {
    std::unique_lock<std::mutex> lock(impl_->watch_mu);
    while (!impl_->watch_wake.wait_for(lock, interval, [this] { return impl_->watch_stop; })) {
      lock.unlock();  // the store and the reload (which logs and counts) take their own locks
      if (impl_->models->FileChangedSinceRead()) (void)ReloadModel("file_changed");
      lock.lock();
    }
  });
}

void GrpcServer::StartSaturationWatch() {
  // Shedding for a second on end marks the replica saturated: its health for the classifier
  // service (what readiness probes and balancers ask) turns NOT_SERVING, so new sessions go to
  // other replicas, while its liveness ("") stays SERVING — a busy replica is not a broken one.
  // Two calm seconds end it. Open sessions are not touched either way.
  impl_->saturation = std::thread([this] {
    using namespace std::chrono_literals;
    constexpr int kShedTicks = 4, kCalmTicks = 8;  // of 250 ms
    std::uint64_t seen = impl_->waiting.shed();
    int shedding = 0, calm = 0;
    bool saturated = false;
    std::unique_lock<std::mutex> lock(impl_->watch_mu);
    while (!impl_->watch_wake.wait_for(lock, 250ms, [this] { return impl_->watch_stop; })) {
      const std::uint64_t now = impl_->waiting.shed();
      const bool shed = now != seen;
      const std::uint64_t shed_in_tick = now - seen;
      seen = now;
      shedding = shed ? shedding + 1 : 0;
      calm = shed ? 0 : calm + 1;
      const bool change = saturated ? calm >= kCalmTicks : shedding >= kShedTicks;
      if (!change) continue;
      saturated = !saturated;
      lock.unlock();  // gRPC's health service, the metrics and the log take their own locks
      if (auto* health = impl_->server->GetHealthCheckService()) {
        health->SetServingStatus(v1::ClassifierService::service_full_name(), !saturated);
      }
      if (impl_->metrics != nullptr) impl_->metrics->SetSaturated(saturated);
      if (impl_->log != nullptr) {
        impl_->log->Write(saturated ? LogLevel::kWarning : LogLevel::kInfo, saturated ? "saturated" : "recovered",
                          {{"replica", impl_->context.replica_id},
                           {"shed_per_second", static_cast<unsigned long long>(shed_in_tick * 4)},
                           {"health", saturated ? "NOT_SERVING" : "SERVING"}});
      }
      lock.lock();
    }
  });
}

void GrpcServer::StopBackgroundThreads() {
  {
    std::lock_guard<std::mutex> lock(impl_->watch_mu);
    impl_->watch_stop = true;
  }
  impl_->watch_wake.notify_all();
  if (impl_->watcher.joinable()) impl_->watcher.join();
  if (impl_->saturation.joinable()) impl_->saturation.join();
}

void GrpcServer::Shutdown(std::chrono::milliseconds grace) {
  std::call_once(impl_->shutdown_once, [&] {
    StopBackgroundThreads();
    // Balancers stop sending new sessions; open ones answer what they hold and are told to
    // reconnect elsewhere (session_registry.h). Whatever is still open at the deadline is cut.
    if (auto* health = impl_->server->GetHealthCheckService()) health->SetServingStatus(false);
    const auto deadline = std::chrono::steady_clock::now() + grace;
    if (grace.count() > 0) {
      impl_->sessions.Drain();
      impl_->sessions.WaitEmpty(deadline);
    }
    const auto left = std::max(deadline - std::chrono::steady_clock::now(), std::chrono::steady_clock::duration::zero());
    impl_->server->Shutdown(std::chrono::system_clock::now() +
                            std::chrono::duration_cast<std::chrono::system_clock::duration>(left));
  });
}

void GrpcServer::Wait() { impl_->server->Wait(); }

}  // namespace pointcull::service
