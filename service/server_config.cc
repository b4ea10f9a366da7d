#include "server_config.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

namespace pointcull::service {
namespace {

using Setter = std::function<Status(ServerConfig&, const std::string&)>;

struct Option {
  const char* flag;  // without the leading "--"
  const char* env;
  const char* help;
  Setter set;
};

Status Bad(const std::string& flag, const std::string& value, const char* expected) {
  return Status(ErrorCode::kInvalidArgument,
                "--" + flag + ": '" + value + "' is not " + expected);
}

Setter String(std::string ServerConfig::*field) {
  return [field](ServerConfig& c, const std::string& v) {
    c.*field = v;
    return Status();
  };
}

template <typename T>
Setter Unsigned(T ServerConfig::*field, const char* flag, T min_value) {
  return [field, flag, min_value](ServerConfig& c, const std::string& v) {
    std::uint64_t parsed = 0;
    auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), parsed);
    if (ec != std::errc() || end != v.data() + v.size() || v.empty() || parsed < static_cast<std::uint64_t>(min_value) ||
        parsed > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
      return Bad(flag, v, "a whole number in range");
    }
    c.*field = static_cast<T>(parsed);
    return Status();
  };
}

Status SetCodecs(ServerConfig& c, const std::string& v) {
  std::vector<Codec> codecs;
  std::stringstream in(v);
  std::string name;
  while (std::getline(in, name, ',')) {
    auto codec = ParseCodec(name.c_str());
    if (!codec.ok()) return Bad("codecs", v, "a comma-separated list of raw, draco, voxel, pcl_octree");
    codecs.push_back(*codec);
  }
  if (codecs.empty()) return Bad("codecs", v, "a non-empty codec list");
  c.codecs = std::move(codecs);
  return Status();
}

Setter Double(double ServerConfig::*field, const char* flag) {
  return [field, flag](ServerConfig& c, const std::string& v) {
    std::istringstream in(v);
    double parsed = 0;
    if (!(in >> parsed) || !in.eof() || !std::isfinite(parsed) || parsed < 0) {
      return Bad(flag, v, "a non-negative number");
    }
    c.*field = parsed;
    return Status();
  };
}

const std::vector<Option>& Options() {
  static const std::vector<Option> options = {
      {"listen", "POINTCULL_LISTEN", "gRPC address, host:port (port 0 picks a free one)",
       String(&ServerConfig::listen_address)},
      {"metrics-listen", "POINTCULL_METRICS_LISTEN", "Prometheus /metrics address; empty = off",
       String(&ServerConfig::metrics_listen)},
      {"model", "POINTCULL_MODEL", "classifier model file (default: the built-in model)",
       String(&ServerConfig::model_path)},
      {"replica-id", "POINTCULL_REPLICA_ID", "name shown to clients (default: host name)",
       String(&ServerConfig::replica_id)},
      {"port-file", "POINTCULL_PORT_FILE", "write the bound gRPC port to this file",
       String(&ServerConfig::port_file)},
      {"workers", "POINTCULL_WORKERS", "frame processing threads (0 = one per core)",
       Unsigned<int>(&ServerConfig::worker_threads, "workers", 0)},
      {"max-message-bytes", "POINTCULL_MAX_MESSAGE_BYTES", "largest accepted message",
       Unsigned<std::uint32_t>(&ServerConfig::max_message_bytes, "max-message-bytes", 1024)},
      {"max-points", "POINTCULL_MAX_POINTS", "most points a frame may carry",
       Unsigned<std::uint32_t>(&ServerConfig::max_points_per_frame, "max-points", 1)},
      {"max-in-flight", "POINTCULL_MAX_IN_FLIGHT", "frames held per session before reading stops",
       Unsigned<std::uint32_t>(&ServerConfig::max_in_flight_frames, "max-in-flight", 1)},
      {"tls-cert", "POINTCULL_TLS_CERT", "PEM certificate chain: TLS on the gRPC port",
       String(&ServerConfig::tls_cert_file)},
      {"tls-key", "POINTCULL_TLS_KEY", "PEM private key of --tls-cert", String(&ServerConfig::tls_key_file)},
      {"tls-client-ca", "POINTCULL_TLS_CLIENT_CA", "PEM CA: robots must present a certificate it signed (mutual TLS)",
       String(&ServerConfig::tls_client_ca_file)},
      {"auth-tokens", "POINTCULL_AUTH_TOKENS",
       "file of '<robot_id> sha256:<digest>' lines: robots must send 'authorization: Bearer <token>'",
       String(&ServerConfig::auth_tokens_file)},
      {"auth-tokens-inline", "POINTCULL_AUTH_TOKENS_INLINE",
       "the same '<robot_id> sha256:<digest>' lines directly, ';'-separated (e.g. from a Secret)",
       String(&ServerConfig::auth_tokens_inline)},
      {"session-key", "POINTCULL_SESSION_KEY",
       "32+ hex digits, the same on every replica: binds session ids to their robot",
       String(&ServerConfig::session_key)},
      {"max-frame-rate", "POINTCULL_MAX_FRAME_RATE", "frames per second one session may send (0 = no limit)",
       Double(&ServerConfig::max_frames_per_second, "max-frame-rate")},
      {"max-sessions", "POINTCULL_MAX_SESSIONS", "sessions this replica holds at once",
       Unsigned<std::uint32_t>(&ServerConfig::max_sessions, "max-sessions", 1)},
      {"max-sessions-per-robot", "POINTCULL_MAX_SESSIONS_PER_ROBOT", "sessions one robot id may hold here",
       Unsigned<std::uint32_t>(&ServerConfig::max_sessions_per_robot, "max-sessions-per-robot", 1)},
      {"max-expansion", "POINTCULL_MAX_EXPANSION", "decoded/payload size ratio limit",
       Unsigned<std::uint32_t>(&ServerConfig::max_expansion_ratio, "max-expansion", 1)},
      {"draco-timeout-ms", "POINTCULL_DRACO_TIMEOUT_MS", "deadline of the contained Draco decoder",
       Unsigned<std::uint32_t>(&ServerConfig::draco_timeout_ms, "draco-timeout-ms", 1)},
      {"pcl-octree-timeout-ms", "POINTCULL_PCL_OCTREE_TIMEOUT_MS", "deadline of the contained PCL octree decoder",
       Unsigned<std::uint32_t>(&ServerConfig::pcl_octree_timeout_ms, "pcl-octree-timeout-ms", 1)},
      {"decoder-helpers", "POINTCULL_DECODER_HELPERS",
       "idle Draco/PCL decoder processes kept for reuse, one stream each (0 = fork per frame)",
       Unsigned<std::uint32_t>(&ServerConfig::decoder_helpers, "decoder-helpers", 0)},
      {"codecs", "POINTCULL_CODECS", "codecs to decode (voxel,draco,raw,pcl_octree)", SetCodecs},
      {"shutdown-grace", "POINTCULL_SHUTDOWN_GRACE", "seconds SIGTERM waits for streams",
       Double(&ServerConfig::shutdown_grace_seconds, "shutdown-grace")},
      {"max-connection-age", "POINTCULL_MAX_CONNECTION_AGE",
       "seconds before a connection is asked to go (rebalancing; 0 = never)",
       Double(&ServerConfig::max_connection_age_seconds, "max-connection-age")},
      {"max-connection-age-grace", "POINTCULL_MAX_CONNECTION_AGE_GRACE",
       "seconds its streams then have before they are cut",
       Double(&ServerConfig::max_connection_age_grace_seconds, "max-connection-age-grace")},
      {"keepalive-time", "POINTCULL_KEEPALIVE_TIME",
       "seconds of silence before the server pings a connection", Double(&ServerConfig::keepalive_time_seconds, "keepalive-time")},
      {"keepalive-timeout", "POINTCULL_KEEPALIVE_TIMEOUT",
       "seconds an unanswered ping waits before the connection is dropped",
       Double(&ServerConfig::keepalive_timeout_seconds, "keepalive-timeout")},
      {"debug-frame-delay-ms", "POINTCULL_DEBUG_FRAME_DELAY_MS",
       "testing aid: delay every frame this long (emulates a slow server)",
       Unsigned<std::uint32_t>(&ServerConfig::debug_frame_delay_ms, "debug-frame-delay-ms", 0)},
      {"threshold-initial", "POINTCULL_THRESHOLD_INITIAL", "entropy threshold of new sessions",
       Double(&ServerConfig::threshold_initial, "threshold-initial")},
      {"threshold-delta", "POINTCULL_THRESHOLD_DELTA", "Algorithm 2 step per cluster",
       Double(&ServerConfig::threshold_delta, "threshold-delta")},
      {"threshold-max", "POINTCULL_THRESHOLD_MAX", "ceiling of the entropy threshold",
       Double(&ServerConfig::threshold_max, "threshold-max")},
  };
  return options;
}

const Option* FindOption(const std::string& flag) {
  for (const Option& o : Options()) {
    if (flag == o.flag) return &o;
  }
  return nullptr;
}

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
  for (const Option& o : Options()) {
    if (const char* v = env ? env(o.env) : nullptr; v != nullptr) {
      if (Status s = o.set(config, v); !s.ok()) {
        return Status(ErrorCode::kInvalidArgument, std::string(o.env) + ": " + s.message());
      }
    }
  }
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      config.show_help = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0) {
      return Status(ErrorCode::kInvalidArgument, "unexpected argument '" + arg + "'");
    }
    std::string name = arg.substr(2);
    std::string value;
    const std::size_t eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const Option* option = FindOption(name);
    if (option == nullptr) {
      return Status(ErrorCode::kInvalidArgument, "unknown flag --" + name + " (see --help)");
    }
    if (!inline_value) {
      if (i + 1 >= args.size()) {
        return Status(ErrorCode::kInvalidArgument, "--" + name + " needs a value");
      }
      value = args[++i];
    }
    if (Status s = option->set(config, value); !s.ok()) return s;
  }
  if (Status s = Validate(config); !s.ok()) return s;
  return config;
}

std::string ServerUsage() {
  std::ostringstream out;
  out << "pointcull-server: the PointCull cloud classifier (gRPC pointcull.v1.ClassifierService)\n\n"
         "usage: pointcull-server [--flag=value ...]\n"
         "       pointcull-server --hash-token ROBOT_ID < token   (prints its --auth-tokens line)\n\n"
         "Every flag can also be set by its environment variable; a flag wins.\n\n";
  for (const Option& o : Options()) {
    out << "  --" << o.flag << "  (" << o.env << ")\n      " << o.help << "\n";
  }
  out << "  --help\n      print this text\n";
  return out.str();
}

}  // namespace pointcull::service
