#include "server_config.h"

#include <unistd.h>

#include <limits>

#include "flags/codec_choices.h"
#include "flags/flag_table.h"

namespace pointcull::service {
namespace {

constexpr std::uint32_t kU32Max = std::numeric_limits<std::uint32_t>::max();
constexpr double kAnyNonNegative = std::numeric_limits<double>::max();

// The server's flags, bound to `c`. Every flag has a POINTCULL_* variable: containers and
// Kubernetes manifests configure the server through its environment.
void DeclareFlags(flags::FlagTable& t, ServerConfig& c) {
  t.String("listen", &c.listen_address, "gRPC address, host:port (port 0 picks a free one)").Env("POINTCULL_LISTEN");
  t.String("metrics-listen", &c.metrics_listen, "Prometheus /metrics address; empty = off")
      .Env("POINTCULL_METRICS_LISTEN");
  t.String("model", &c.model_path, "classifier model file (default: the built-in model)").Env("POINTCULL_MODEL");
  t.Real("model-watch", &c.model_watch_seconds, 0, kAnyNonNegative,
         "seconds between checks of the --model file; a changed file is reloaded (0 = only on SIGHUP)")
      .Env("POINTCULL_MODEL_WATCH");
  t.Choice("log-format", &c.log_format, {"text", "json"}, "log lines for people (text) or collectors (json)")
      .Env("POINTCULL_LOG_FORMAT");
  t.Choice("log-level", &c.log_level, {"debug", "info", "warning", "error"},
           "least severe level logged (debug adds a line per frame)")
      .Env("POINTCULL_LOG_LEVEL");
  t.String("replica-id", &c.replica_id, "name shown to clients (default: host name)").Env("POINTCULL_REPLICA_ID");
  t.String("port-file", &c.port_file, "write the bound gRPC port to this file (line 2: \"metrics PORT\" when metrics are served)").Env("POINTCULL_PORT_FILE");
  t.Int("workers", &c.worker_threads, 0, std::numeric_limits<int>::max(), "frame processing threads (0 = one per core)")
      .Env("POINTCULL_WORKERS");
  t.Int("max-message-bytes", &c.max_message_bytes, 1024u, kU32Max, "largest accepted message")
      .Env("POINTCULL_MAX_MESSAGE_BYTES");
  t.Int("max-points", &c.max_points_per_frame, 1u, kU32Max, "most points a frame may carry").Env("POINTCULL_MAX_POINTS");
  t.Int("max-frame-voxels", &c.max_frame_voxels, 1u, kU32Max,
        "voxels of a frame the pipeline works on; beyond, the nearest are kept").Env("POINTCULL_MAX_FRAME_VOXELS");
  t.Int("max-unfiltered-voxels", &c.max_unfiltered_voxels, 0u, kU32Max,
        "voxels of a frame that arrived unfiltered (voxelized by the server), nearest first (0 = max-frame-voxels)")
      .Env("POINTCULL_MAX_UNFILTERED_VOXELS");
  t.Int("max-in-flight", &c.max_in_flight_frames, 1u, kU32Max, "frames held per session before reading stops")
      .Env("POINTCULL_MAX_IN_FLIGHT");
  t.Int("queue-budget-ms", &c.queue_budget_ms, 1u, kU32Max,
        "a frame waiting longer for a worker is answered OVERLOADED, unprocessed").Env("POINTCULL_QUEUE_BUDGET_MS");
  t.Int("max-waiting-frames", &c.max_waiting_frames, 0u, kU32Max,
        "frames of all sessions received and not yet processed; more are answered OVERLOADED (0 = 64 per worker, >= 256)")
      .Env("POINTCULL_MAX_WAITING_FRAMES");
  t.String("tls-cert", &c.tls_cert_file, "PEM certificate chain: TLS on the gRPC port").Env("POINTCULL_TLS_CERT");
  t.String("tls-key", &c.tls_key_file, "PEM private key of --tls-cert").Env("POINTCULL_TLS_KEY");
  t.String("tls-client-ca", &c.tls_client_ca_file, "PEM CA: robots must present a certificate it signed (mutual TLS)")
      .Env("POINTCULL_TLS_CLIENT_CA");
  t.String("auth-tokens", &c.auth_tokens_file,
           "file of '<robot_id> sha256:<digest>' lines: robots must send 'authorization: Bearer <token>'")
      .Env("POINTCULL_AUTH_TOKENS");
  t.String("auth-tokens-inline", &c.auth_tokens_inline,
           "the same '<robot_id> sha256:<digest>' lines directly, ';'-separated (e.g. from a Secret)")
      .Secret()
      .Env("POINTCULL_AUTH_TOKENS_INLINE");
  t.String("session-key", &c.session_key, "32+ hex digits, the same on every replica: binds session ids to their robot")
      .Secret()
      .Env("POINTCULL_SESSION_KEY");
  t.Real("max-frame-rate", &c.max_frames_per_second, 0, kAnyNonNegative,
         "frames per second one session may send (0 = no limit)")
      .Env("POINTCULL_MAX_FRAME_RATE");
  t.Int("max-sessions", &c.max_sessions, 1u, kU32Max, "sessions this replica holds at once").Env("POINTCULL_MAX_SESSIONS");
  t.Int("max-sessions-per-robot", &c.max_sessions_per_robot, 1u, kU32Max, "sessions one robot id may hold here")
      .Env("POINTCULL_MAX_SESSIONS_PER_ROBOT");
  t.Int("max-expansion", &c.max_expansion_ratio, 1u, kU32Max, "decoded/payload size ratio limit")
      .Env("POINTCULL_MAX_EXPANSION");
  t.Int("draco-timeout-ms", &c.draco_timeout_ms, 1u, kU32Max, "deadline of the contained Draco decoder")
      .Env("POINTCULL_DRACO_TIMEOUT_MS");
  t.Int("pcl-octree-timeout-ms", &c.pcl_octree_timeout_ms, 1u, kU32Max, "deadline of the contained PCL octree decoder")
      .Env("POINTCULL_PCL_OCTREE_TIMEOUT_MS");
  t.Int("decoder-helpers", &c.decoder_helpers, 0u, kU32Max,
        "idle Draco/PCL decoder processes kept for reuse, one stream each (0 = fork per frame)")
      .Env("POINTCULL_DECODER_HELPERS");
  t.EnumList("codecs", &c.codecs, flags::CodecChoices(), "codecs to decode")
      .Env("POINTCULL_CODECS");
  t.Real("shutdown-grace", &c.shutdown_grace_seconds, 0, kAnyNonNegative, "seconds SIGTERM waits for streams")
      .Env("POINTCULL_SHUTDOWN_GRACE");
  t.Real("max-connection-age", &c.max_connection_age_seconds, 0, kAnyNonNegative,
         "seconds before a connection is asked to go (rebalancing; 0 = never)")
      .Env("POINTCULL_MAX_CONNECTION_AGE");
  t.Real("max-connection-age-grace", &c.max_connection_age_grace_seconds, 0, kAnyNonNegative,
         "seconds its streams then have before they are cut")
      .Env("POINTCULL_MAX_CONNECTION_AGE_GRACE");
  t.Real("keepalive-time", &c.keepalive_time_seconds, 0, kAnyNonNegative,
         "seconds of silence before the server pings a connection")
      .Env("POINTCULL_KEEPALIVE_TIME");
  t.Real("keepalive-timeout", &c.keepalive_timeout_seconds, 0, kAnyNonNegative,
         "seconds an unanswered ping waits before the connection is dropped")
      .Env("POINTCULL_KEEPALIVE_TIMEOUT");
  t.Int("debug-frame-delay-ms", &c.debug_frame_delay_ms, 0u, kU32Max,
        "testing aid: delay every frame this long (emulates a slow server)")
      .Env("POINTCULL_DEBUG_FRAME_DELAY_MS");
  t.Real("threshold-initial", &c.threshold_initial, 0, kAnyNonNegative, "entropy threshold of new sessions")
      .Env("POINTCULL_THRESHOLD_INITIAL");
  t.Real("threshold-delta", &c.threshold_delta, 0, kAnyNonNegative, "Algorithm 2 step per cluster")
      .Env("POINTCULL_THRESHOLD_DELTA");
  t.Real("threshold-max", &c.threshold_max, 0, kAnyNonNegative, "ceiling of the entropy threshold")
      .Env("POINTCULL_THRESHOLD_MAX");
}

constexpr const char* kAbout =
    "pointcull-server: the PointCull cloud classifier (gRPC pointcull.v1.ClassifierService)\n\n"
    "usage: pointcull-server [--flag=value ...]\n"
    "       pointcull-server --hash-token ROBOT_ID < token   (prints its --auth-tokens line)\n\n"
    "Every flag can also be set by its environment variable; a flag wins.\n";

Status Validate(const ServerConfig& c) {
  if (c.listen_address.empty()) return Status(ErrorCode::kInvalidArgument, "--listen is empty");
  if (c.threshold_initial > c.threshold_max) {
    return Status(ErrorCode::kInvalidArgument, "--threshold-initial exceeds --threshold-max");
  }
  return Status();
}

}  // namespace

Result<ServerConfig> ParseServerConfig(const std::vector<std::string>& args, const EnvLookup& env) {
  ServerConfig config;
  flags::FlagTable table("pointcull-server", kAbout);
  DeclareFlags(table, config);
  if (Status s = table.Parse(args, env); !s.ok()) return s;
  config.show_help = table.help_requested();
  if (config.show_help) return config;  // help is printed whatever else the command line holds
  if (Status s = Validate(config); !s.ok()) return s;
  return config;
}

std::vector<std::string> EffectiveConfiguration(const ServerConfig& config) {
  // Declared over a copy of the parsed configuration, the table's shown defaults are its values.
  ServerConfig copy = config;
  flags::FlagTable table("pointcull-server", kAbout);
  DeclareFlags(table, copy);
  std::vector<std::string> lines;
  for (const auto& [name, value] : table.ShownValues()) lines.push_back(name + "=" + value);
  return lines;
}

std::string ReplicaName(const ServerConfig& config) {
  if (!config.replica_id.empty()) return config.replica_id;
  char name[256] = {};
  if (gethostname(name, sizeof(name) - 1) != 0) return "unknown";
  return name;
}

std::string ServerUsage() {
  ServerConfig defaults;
  flags::FlagTable table("pointcull-server", kAbout);
  DeclareFlags(table, defaults);
  return table.Usage();
}

}  // namespace pointcull::service
