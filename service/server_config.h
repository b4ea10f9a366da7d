#ifndef POINTCULL_SERVICE_SERVER_CONFIG_H_
#define POINTCULL_SERVICE_SERVER_CONFIG_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/status.h"

namespace pointcull::service {

/// Everything pointcull-server can be told, by flag (--name=value or --name value) or by
/// environment variable (POINTCULL_NAME); a flag wins over the environment.
struct ServerConfig {
  std::string listen_address = "0.0.0.0:50051";
  /// Prometheus /metrics endpoint; empty disables it.
  std::string metrics_listen = "0.0.0.0:9464";
  /// TLS on the gRPC port: PEM files of the server's certificate chain and key (both or neither).
  /// With tls_client_ca_file too, mutual TLS: robots must present a certificate that CA signed.
  std::string tls_cert_file, tls_key_file, tls_client_ca_file;
  /// Per-robot bearer tokens, stored as SHA-256 digests (see service/grpc/robot_auth.h); empty =
  /// no token check. The session key (hex, the same on every replica) binds session ids to robots.
  std::string auth_tokens_file;
  /// The same lines given directly (e.g. from a Kubernetes Secret in the environment), separated
  /// by ';' or newlines; added to the file's.
  std::string auth_tokens_inline;
  std::string session_key;
  /// Classifier model file; empty uses the built-in default model.
  std::string model_path;
  /// Seconds between checks of model_path for a new file (reloaded like on SIGHUP); 0 = only SIGHUP.
  double model_watch_seconds = 0;
  /// "text" or "json" (one object per line); "debug", "info", "warning" or "error".
  std::string log_format = "text";
  std::string log_level = "info";
  /// Shown to clients and operators; defaults to the host name.
  std::string replica_id;
  /// When set, the bound gRPC port is written here once the server listens (for port 0).
  std::string port_file;
  int worker_threads = 0;  ///< 0 = one per core.
  std::uint32_t max_message_bytes = 16u << 20;
  std::uint32_t max_points_per_frame = 500000;
  /// Voxels of one frame the vision pipeline works on (after voxelizing a dense frame at the
  /// session's edge): a frame over it keeps its voxels nearest the sensor, so no frame a client may
  /// send costs more than a room the SDK filtered (office1: 33 k voxels).
  std::uint32_t max_frame_voxels = 40000;
  /// ... and of a frame that arrived unfiltered (the server voxelized it), after its plane is
  /// removed: the nearest this many, what ~15 ms of one core analyses (PipelineOptions).
  std::uint32_t max_unfiltered_voxels = 5000;
  std::uint32_t max_in_flight_frames = 8;
  /// Overload: a frame that waited longer than this from its arrival to a worker (behind other
  /// sessions' frames or its own session's) is answered FRAME_ERROR_OVERLOADED unprocessed: its
  /// label would come too late to use.
  /// So is a frame that arrives with max_waiting_frames of all sessions already received and not
  /// yet taken by a worker (0: 64 per worker, at least 256): a bound on what waiting frames hold
  /// in memory, where the budget bounds how long they wait.
  std::uint32_t queue_budget_ms = 40;
  std::uint32_t max_waiting_frames = 0;
  /// Sessions a replica holds at once, and sessions one robot id may hold on it; beyond either a
  /// new stream ends with RESOURCE_EXHAUSTED (a robot that reconnects in a loop cannot crowd out
  /// the others).
  std::uint32_t max_sessions = 10000;
  /// Frames per second one session may send (a burst of as many is allowed); frames beyond it are
  /// answered with FRAME_ERROR_RATE_LIMITED unprocessed, so a flooding robot cannot take the
  /// workers from the others. 0 = no limit.
  double max_frames_per_second = 60;
  std::uint32_t max_sessions_per_robot = 4;
  std::uint32_t max_expansion_ratio = 256;
  /// Deadlines of the contained Draco and PCL octree decoders (helper processes): a frame over
  /// them is answered FRAME_ERROR_CORRUPT. Raise them on slow hardware.
  std::uint32_t draco_timeout_ms = 250;
  std::uint32_t pcl_octree_timeout_ms = 2000;
  /// Idle decoder helper processes kept for reuse (each serves one stream only); 0 forks one per
  /// frame. Set it near the number of sessions sending Draco or PCL octree frames at once.
  std::uint32_t decoder_helpers = 64;
  /// Codecs this replica decodes. Draco and PCL octree frames decode in helper processes.
  std::vector<Codec> codecs = {Codec::kVoxel, Codec::kDraco, Codec::kRaw, Codec::kPclOctree};
  double shutdown_grace_seconds = 10.0;
  /// Connections older than this get a GOAWAY (their streams then have max_connection_age_grace
  /// to end before being cut), so robots that connect to replicas directly (Kubernetes headless
  /// service, client-side round_robin) spread onto new replicas over time. 0 = never.
  double max_connection_age_seconds = 1800.0;
  double max_connection_age_grace_seconds = 300.0;
  /// The server pings each connection after this long without traffic and drops it when the ping
  /// is not answered within the timeout: a robot that vanished without closing its TCP connection
  /// (power loss, Wi-Fi gone) frees its session and its slot in the per-robot limit.
  double keepalive_time_seconds = 20.0;
  double keepalive_timeout_seconds = 10.0;
  /// Testing aid: every frame waits this long before processing (emulates a slow link or server).
  std::uint32_t debug_frame_delay_ms = 0;
  /// Algorithm 2: start value for new sessions, step per cluster, ceiling.
  double threshold_initial = 0.02;
  double threshold_delta = 0.002;
  double threshold_max = 0.1;
  bool show_help = false;
};

using EnvLookup = std::function<const char*(const char*)>;

/// Parses flags (args excludes the program name) over the environment over the defaults, then
/// validates the result. Unknown flags and malformed values are kInvalidArgument errors naming
/// the flag.
Result<ServerConfig> ParseServerConfig(const std::vector<std::string>& args, const EnvLookup& env);

/// config.replica_id, or the host name when it is empty: the name on every log line and metric.
std::string ReplicaName(const ServerConfig& config);

/// The --help text.
std::string ServerUsage();

/// One "flag=value" line per flag, as `config` holds them (secrets show "<redacted>"): what the
/// server logs at start, so an operator sees what a replica runs with.
std::vector<std::string> EffectiveConfiguration(const ServerConfig& config);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_SERVER_CONFIG_H_
